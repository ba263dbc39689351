"""The README and the docs pages say what the code does: their tables and links are checked here
(their code blocks are run by the root conftest.py, their images by test_docs_figures.py)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from arm_async.params import PARAMS, specs_for
from arm_async.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _table(page: str, header: str) -> list[list[str]]:
    """The rows of the Markdown table in ``page`` whose header row starts with ``header``."""
    lines = (DOCS / page).read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def _range(cell: str) -> tuple[float, float]:
    low, high = re.fullmatch(r"\[(\S+), (\S+)\]", cell).groups()  # type: ignore[union-attr]
    return float(low), float(high)


def test_the_safety_page_gives_every_parameter_its_range_as_the_specs_have_it() -> None:
    rows = {row[0].strip("`"): row for row in _table("safety.md", "| parameter |")}
    other = specs_for(load_scene(str(ROOT / "tests" / "scenes" / "three_joint.xml")))
    for specs, column in ((PARAMS, 3), (other, 5)):
        documented = set()
        for name, spec in specs.items():
            generic = re.sub(r"_joint_\d+_", "_joint_N_", name)
            assert generic in rows, f"docs/safety.md has no row for {name}"
            assert _range(rows[generic][column]) == (spec.low, spec.high), f"{name}: the page's range is stale"
            if specs is PARAMS:  # other arms: rad, or m for a slide joint, and defaults from the MJCF
                assert rows[generic][1].split()[0] == spec.unit, f"{name}: the page's unit is stale"
                default = rows[generic][2].replace("2π", repr(2 * math.pi))
                assert math.isclose(float(default), spec.default), f"{name}: the page's default is stale"  # type: ignore[arg-type]
            documented.add(generic)
        assert documented == set(rows), f"rows for parameters that do not exist: {set(rows) - documented}"


def test_the_benchmark_page_says_how_each_figure_is_measured_as_the_bench_does() -> None:
    page = (DOCS / "benchmark.md").read_text()
    bench = json.loads((DOCS / "bench.json").read_text())
    hows = {name: figure["how"] for name, figure in bench.items() if isinstance(figure, dict) and "how" in figure}
    assert len(hows) >= 10
    for name, how in hows.items():
        assert f"`{name}`**: {how}\n" in page, f"docs/benchmark.md: figure {name}'s 'how' differs from docs/bench.json"


def test_the_readme_is_short_and_links_every_page() -> None:
    readme = (ROOT / "README.md").read_text()
    assert len(readme.encode()) <= 15_000
    linked = set(re.findall(r"\]\((docs/[\w/.-]+\.md)(?:#[\w-]+)?\)", readme))
    pages = {f"docs/{p.name}" for p in DOCS.glob("*.md")} | {"docs/reference/arm_async.md"}
    assert pages <= linked, f"the README links no {sorted(pages - linked)}"
    for page in linked:
        assert (ROOT / page).is_file(), page


@pytest.mark.parametrize("command", ["pip install . && arm-async demo", "pip install -e '.[test]' && pytest"])
def test_the_readme_keeps_the_two_commands_and_ci_runs_the_second(command: str) -> None:
    assert f"```sh\n{command}\n```" in (ROOT / "README.md").read_text()
    if "pytest" in command:
        assert command in (ROOT / ".ci" / "run").read_text().splitlines()


def test_every_page_is_in_the_site_navigation() -> None:
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in DOCS.rglob("*.md"):
        assert f": {page.relative_to(DOCS).as_posix()}\n" in nav, f"mkdocs.yml's nav lacks {page.name}"
