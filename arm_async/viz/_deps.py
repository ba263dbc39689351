"""The optional packages of the ``viz`` extra, imported with an error that says how to get them."""

from __future__ import annotations

from importlib import import_module
from types import ModuleType

__all__ = ("MissingExtra", "need")

#: Import name -> the PyPI package that provides it.
PACKAGES = {
    "foxglove": "foxglove-sdk",
    "mcap": "mcap",
    "mcap_protobuf": "mcap-protobuf-support",
    "matplotlib": "matplotlib",
    "imageio_ffmpeg": "imageio-ffmpeg",
    "PIL": "pillow",
    "websockets": "websockets",
}


class MissingExtra(ImportError):
    """A package of the ``viz`` extra is not installed; the message names the install command."""


def need(module: str, what: str) -> ModuleType:
    """Import ``module`` for ``what`` (e.g. "the Foxglove live view"), or raise ``MissingExtra``."""
    try:
        return import_module(module)
    except ImportError as exc:
        top = module.split(".")[0]
        package = PACKAGES.get(top, top)
        raise MissingExtra(
            f"{what} needs the Python package {package!r}, which is not installed ({exc}); "
            "install the viz extra: pip install 'arm_async[viz]' (from a clone: pip install '.[viz]')"
        ) from None
