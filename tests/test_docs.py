"""The documentation cannot drift from the code: the generated references
(command line, scenario file, grasp limits) and the tables rendered from committed data are
regenerated and compared with the committed pages; README stays short; no page
cites an issue number; every docs/ page a docstring cites exists."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "docs" / "generated"
ISSUE = re.compile(r"\bissues?\s*#?\d+", re.IGNORECASE)


@pytest.fixture(scope="module")
def gen_docs():
    spec = importlib.util.spec_from_file_location("gen_docs", ROOT / "scripts" / "gen_docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def regenerated(gen_docs, tmp_path_factory):
    out = tmp_path_factory.mktemp("generated")
    return {p.name: p.read_text() for p in gen_docs.generate(out)}


@pytest.mark.parametrize("name", ["cli.md", "scenario.md", "grasp_limits.md"])
def test_generated_reference_is_up_to_date(regenerated, name):
    committed = (GENERATED / name).read_text()
    assert regenerated[name] == committed, (
        f"docs/generated/{name} no longer matches the code: run `python scripts/gen_docs.py` and commit it"
    )


def test_tables_from_committed_data_are_up_to_date(regenerated):
    stale = [n for n, text in regenerated.items() if (GENERATED / n).read_text() != text]
    assert not stale, f"stale generated pages {stale}: run `python scripts/gen_docs.py` and commit them"


def test_cli_reference_lists_every_command(regenerated):
    for command in ("analyze", "track", "experiment", "validate", "lift", "map", "sweep", "diagram"):
        assert f"## rolldrake {command}\n" in regenerated["cli.md"]


def test_scenario_reference_shows_the_limits_table(gen_docs, regenerated):
    ranges, choices, _ = gen_docs.limits()
    text = regenerated["scenario.md"]
    assert "| `plant.time_step` | number | `0.001` |" in text
    for pattern in ranges:
        path = pattern.replace(".*", ".NAME").replace("*", "NAME")
        assert f"`{path}`" in text, pattern
    for pattern in choices:
        assert f"`{pattern}`" in text, pattern


def test_grasp_reference_shows_the_limits_tables_grasp_section(regenerated):
    """The grasp file reference includes the generated limits, and the page lists every GRASP_*
    limit of the table (each used by `limits.grasp_table`)."""
    import inspect

    from rolldrake.inputs import limits

    assert '--8<-- "docs/generated/grasp_limits.md"' in (ROOT / "docs" / "reference" / "grasp-file.md").read_text()
    for field, limit in limits.grasp_table():
        assert f"| `{field}` | {limit} |" in regenerated["grasp_limits.md"]
    source = inspect.getsource(limits.grasp_table)
    for name in (n for n in dir(limits) if n.startswith("GRASP_")):
        assert name in source, f"{name}: not on the grasp file reference"


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; move the rest into the docs site"


def test_no_issue_numbers_in_readme_or_docs():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    found = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in pages for m in ISSUE.finditer(p.read_text())]
    assert not found, found


def test_docstrings_cite_pages_that_exist():
    """The code, the shipped models and the scripts cite docs pages that exist (and modules by paths that exist)."""
    cited = set()
    files = [*(ROOT / "rolldrake").rglob("*.py"), *(ROOT / "models").rglob("*.*"), *(ROOT / "scripts").glob("*")]
    for path in (p for p in files if p.suffix in (".py", ".sdf", ".yaml", ".xml", "")):
        text = path.read_text()
        assert "docs/assumptions.md" not in text, f"{path}: cites docs/assumptions.md (now docs/decisions/)"
        cited |= {(path, m) for m in re.findall(r"docs/[\w/.-]+\.md", text)}
        cited |= {(path, m) for m in re.findall(r"rolldrake/[\w/]+\.py", text)}
    missing = [f"{p.relative_to(ROOT)}: {page}" for p, page in cited if not (ROOT / page).exists()]
    assert not missing, missing
