"""Reading TOML files (launch configs, parameter files) with one-line errors naming the file."""

from __future__ import annotations

import tomllib
from os import PathLike
from pathlib import Path
from typing import Any

from .errors import ConfigError

__all__ = ("read_toml",)


def read_toml(path: str | PathLike[str], error: type[ValueError] = ConfigError) -> dict[str, Any]:
    """Parse a TOML file; ``error`` names the file and what is wrong."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except OSError as exc:
        raise error(f"{p}: cannot read it ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{p}: not valid TOML ({exc})") from None
