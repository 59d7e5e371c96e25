"""Every number the README and the docs quote from a run comes from the run's JSON and still matches
what the code gives (docs/decisions/published-numbers.md).

(a) Regeneration drift: each `<!-- num:SOURCE#PATH|SPEC -->value<!-- /num -->` marker of README.md and
the hand-written docs pages holds exactly what scripts/gen_docs.py renders from docs/data/SOURCE.
(b) Rerun drift: the quick commands of docs/data/published.json (the analyses, two refusals) are run again, as
scripts/published_runs.py runs them, and must print the committed output within the noise stated in
`NOISE`; `analyze --json` of every shipped grasp must give the recorded report.
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "docs" / "data" / "published.json"
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")

# The analysis is deterministic (SVD rank decisions, CLP's simplex), so a rerun on this machine prints the
# same characters; another BLAS or CPU changes singular values in their last bits and the LP solution within
# CLP's tolerance (1e-7). Printed numbers: within one unit of the last printed digit of the margin (3
# decimals), which allows a rounding flip and nothing else (integers such as ranks and I_M must be equal).
NOISE = 1e-3
# The JSON report's floats (margin, lp_z_min, singular values): relative 1e-6 (CLP's tolerance 1e-7, with
# room), absolute 1e-9 for values that are 0.
REL, ABS = 1e-6, 1e-9


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


QUICK = [key for key, command in _load("published_runs").COMMANDS.items() if command[1]]


@pytest.fixture(scope="module")
def gen_docs():
    return _load("gen_docs")


@pytest.fixture(scope="module")
def published_runs():
    return _load("published_runs")


@pytest.fixture(scope="module")
def record():
    return json.loads(RECORD.read_text())


def differences(committed: str, fresh: str, noise: float) -> list[str]:
    """Where two outputs differ beyond `noise`: a word that changed, or a number further than noise."""
    words_c, words_f = NUMBER.split(committed), NUMBER.split(fresh)
    nums_c, nums_f = NUMBER.findall(committed), NUMBER.findall(fresh)
    if words_c != words_f or len(nums_c) != len(nums_f):
        lines = [f"- {a}\n+ {b}" for a, b in zip(committed.splitlines(), fresh.splitlines()) if a != b]
        return lines or [f"- {committed!r}\n+ {fresh!r}"]
    return [f"{a} -> {b}" for a, b in zip(nums_c, nums_f) if abs(float(a) - float(b)) > noise]


def test_differences_sees_a_changed_number_and_a_changed_word():
    assert differences("margin 1.000, I_M 4", "margin 1.000, I_M 4", NOISE) == []
    assert differences("margin 1.000", "margin 0.9995", NOISE) == []
    assert differences("margin 1.000", "margin 0.910", NOISE) == ["1.000 -> 0.910"]
    assert differences("I_M 4", "I_M 5", NOISE) == ["4 -> 5"]
    assert differences("Cond.3 yes", "Cond.3 no", NOISE)


def test_every_marked_number_matches_its_source(gen_docs):
    stale = gen_docs.stale_numbers()
    assert not stale, "numbers that no longer match their source (run `python scripts/gen_docs.py`):\n" + "\n".join(
        stale
    )


def test_markers_are_well_formed(gen_docs):
    """A marker the pattern does not match would be skipped silently: every opening has its closing."""
    for page in gen_docs.number_pages():
        text = page.read_text()
        opened, matched = text.count("<!-- num:"), len(gen_docs.NUMBER.findall(text))
        assert opened == matched == text.count("<!-- /num -->"), f"{page.relative_to(ROOT)}: a marker is not closed"


def test_a_marker_is_filled_from_its_source(gen_docs):
    text = "margin <!-- num:published.json#analyze/sec9/margin|.3f -->0.910<!-- /num --> (hand-set)"
    filled = gen_docs.fill_numbers(text)
    assert filled != text
    assert gen_docs.number_value("published.json#analyze/fig3a/margin|.3f") == "0.000"
    assert gen_docs.number_value("published.json#analyze/sec9/I_M") == "4"  # Section IX: I_M = 4 (eq. 27)
    assert gen_docs.number_value("runs/experiment_point/summary.json#expected_lag/right.y|*1e3:.2f") == "0.94"
    # any JSON under docs/data/ serves, with no code (the lift sweep's counts, the hand set's ...)
    hand_set = json.loads((ROOT / "docs" / "data" / "hand_set.json").read_text())
    assert gen_docs.number_value("hand_set.json#hands") == str(hand_set["hands"])
    assert gen_docs.number_value("hand_set.json#rows/0/grasp") == str(hand_set["rows"][0]["grasp"])


def test_the_record_holds_every_command(published_runs, record):
    missing = [k for k in published_runs.COMMANDS if k not in record["commands"]]
    assert not missing, f"not run yet: {missing} (python scripts/published_runs.py --only {' '.join(missing)})"
    for key, (shown, *_) in published_runs.COMMANDS.items():
        assert record["commands"][key]["command"] == shown, key


@pytest.mark.parametrize("key", QUICK)
def test_quick_commands_print_the_published_output_again(published_runs, record, key):
    committed, fresh = record["commands"][key], published_runs.run(key)
    assert fresh["exit"] == committed["exit"], (key, fresh["output"])
    diff = differences(committed["output"], fresh["output"], NOISE)
    assert not diff, f"{key}: `{committed['command']}` now prints otherwise:\n" + "\n".join(diff)


def _same(a, b, path="") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(a)} -> {sorted(b)}"]
        return [d for k in a for d in _same(a[k], b[k], f"{path}/{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _same(x, y, f"{path}/{i}")]
    if isinstance(a, float) and isinstance(b, float):
        return [] if math.isclose(a, b, rel_tol=REL, abs_tol=ABS) else [f"{path}: {a} -> {b}"]
    return [] if a == b else [f"{path}: {a} -> {b}"]  # ints, bools, names: equal


def test_shipped_grasps_analyse_as_published(published_runs, record):
    fresh = published_runs.analyze_shipped()
    assert sorted(fresh) == sorted(record["analyze"]), "the shipped grasps changed: rerun scripts/published_runs.py"
    diff = [d for name in fresh for d in _same(record["analyze"][name], fresh[name], name)]
    assert not diff, "analyze --json now reports otherwise:\n" + "\n".join(diff)


def test_grasp_files_quote_the_margin_analyze_prints(record):
    """A grasp file's comment that quotes its friction margin quotes what `analyze` prints (3 decimals)."""
    for name, report in record["analyze"].items():
        comments = " ".join(
            line.split("#", 1)[1]
            for line in (ROOT / "models" / "grasps" / f"{name}.yaml").read_text().splitlines()
            if "#" in line
        )
        for quoted in re.findall(r"\bmargin\b(?!\.md)\D{0,40}?(\d+(?:\.\d+)?)", comments):
            assert abs(float(quoted) - report["margin"]) < 5e-4, f"models/grasps/{name}.yaml quotes margin {quoted}"


# A console block outside the markers with a line a run prints (not the `$` line) is a typed number.
RUN_OUTPUT = re.compile(
    r"final error|rows with a verdict|rows pass|Cond\.1|realtime factor|TABLE I|rise left|runs in|cells in"
)
# Typed on purpose, each with its reason:
TYPED = {
    # the lift pages' outputs: rebuilt by the lift work, its numbers to come from docs/data JSON there
    ("README.md", "$ .venv/bin/rolldrake lift"),
    ("docs/how-to/lift.md", "$ .venv/bin/rolldrake lift"),
    # a sweep of 363 runs takes minutes on 2 workers; not rerun for the docs yet
    ("docs/how-to/sweep.md", "$ .venv/bin/rolldrake sweep"),
}


def test_run_outputs_in_the_pages_are_recorded(gen_docs):
    """Console blocks that show what a run printed sit inside a marker (or are listed in TYPED with why)."""
    typed = []
    for page in gen_docs.number_pages():
        rel = str(page.relative_to(ROOT))
        text = gen_docs.NUMBER.sub("", page.read_text())
        for block in re.findall(r"```console\n(.*?)```", text, re.S):
            lines = block.splitlines()
            if any(not line.startswith("$") and RUN_OUTPUT.search(line) for line in lines):
                if not any(rel == p and any(line.startswith(c) for line in lines) for p, c in TYPED):
                    typed.append(f"{rel}: {lines[0]}")
    assert not typed, "run output typed into a page (record it in scripts/published_runs.py):\n" + "\n".join(typed)
