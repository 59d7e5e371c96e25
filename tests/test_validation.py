"""`rolldrake validate --quick`: every topic has rows with numbers, every row
passes, the outputs are written; the rigid-model predictions it checks
against are hand-derived where they can be."""

import json
import subprocess
import sys

import numpy as np
import pytest

from rolldrake.analysis import load_grasp
from rolldrake.inputs.paths import MODELS

TOPICS = ("contact_kinematics", "motion", "contact_force", "condition_1", "condition_3", "ideal_model")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    proc = subprocess.run(
        [sys.executable, "-m", "rolldrake", "validate", "--quick", "--out", str(out)], capture_output=True, text=True
    )
    return proc, out


def test_quick_validation_passes_every_row(quick):
    proc, out = quick
    assert proc.returncode == 0, proc.stdout + proc.stderr
    doc = json.loads((out / "validation.json").read_text())
    rows = doc["rows"]
    assert doc["failed"] == 0 and doc["passed"] + doc["findings"] == len(rows)
    for topic in TOPICS:
        assert any(r["topic"] == topic for r in rows), topic
    for r in rows:
        assert {"topic", "name", "predicted", "measured", "tolerance", "passed"} <= r.keys()
        assert all(isinstance(r[k], (int, float)) and np.isfinite(r[k]) for k in ("predicted", "measured", "tolerance"))
        assert r["passed"] is True or (
            r["finding"] and r["contact_model"] == "hydroelastic"
        )  # the only finding (docs/decisions/validation-tolerances.md)
    kinds = {
        r["contact_model"].split(",")[0]
        for r in rows
        if r["topic"] in ("contact_kinematics", "motion", "contact_force")
    }
    assert kinds == {"point", "hydroelastic"}
    names = " ".join(r["name"] for r in rows if r["topic"] == "contact_kinematics")
    assert "disc on a line" in names and "disc on disc" in names and "ellipse" in names
    for png in ("contact_kinematics.png", "contact_force.png", "condition_1.png", "condition_3.png", "ideal_model.png"):
        assert (out / png).stat().st_size > 10_000
    md = (out / "validation.md").read_text()
    assert md.count("\n| ") == len(rows) + 2  # header, separator, one line per row
    # written through runs.output: no temporary file or staging directory left behind
    assert sorted(p.name for p in out.iterdir()) == sorted([*doc["plots"], "validation.json", "validation.md"])


def test_quick_validation_rows_carry_the_physics(quick):
    """The rows compare real quantities: the Fig. 6 pads roll millimetres,
    eq. 11's force is the squeeze's size, the locked Fig. 3(b) discs fall."""
    rows = json.loads((quick[1] / "validation.json").read_text())["rows"]
    travel = [abs(r["measured"]) for r in rows if "travel along the pad" in r["name"]]
    assert min(travel) > 1e-3
    normal = [r for r in rows if r["topic"] == "contact_force" and r["name"].endswith("normal")]
    assert all(r["measured"] > 5.0 and r["error"] < 0.05 * r["measured"] for r in normal)
    fall = [r for r in rows if r["topic"] == "condition_1" and r["name"].startswith("fig3b") and "y-ddot" in r["name"]]
    assert fall and all(r["measured"] < -5.0 for r in fall)
    moves = {
        r["name"][:5]: (r["predicted"], r["measured"])
        for r in rows
        if r["topic"] == "condition_1" and "move (1)" in r["name"]
    }
    assert moves == {"fig3b": (1.0, 1.0), "fig3c": (0.0, 0.0)}
    c3 = {r["name"]: r["measured"] for r in rows if r["topic"] == "condition_3" and "followed" in r["name"]}
    flags = [k for k, v in c3.items() if v == 0.0]  # exact: outcome flags, float(bool) 0.0 or 1.0
    assert len(c3) == 4 and flags == [
        "fig3a (Condition 3 fails): left.y down 1.7 cm, peak 1 g; followed (1) or not (0)"
    ]
    ideal = [r for r in rows if r["name"].startswith("ideal model, k_d = 0")]
    assert len(ideal) == 4 and all(r["passed"] and r["error"] < 0.03 * abs(r["predicted"]) + 1e-9 for r in ideal)
    (kd0,) = [r for r in rows if r["name"].startswith("Drake point contact, k_d = 0")]
    # the ideal model's k_d = 0 forces pull, Drake's contacts let go
    assert kd0["predicted"] == 0.0 and kd0["measured"] == 0.0  # exact: outcome flags, float(bool)


def test_kernel_acceleration_of_fig3b_is_a_rolling_disc():
    """Fingers fixed at the line of centres: each disc pivots on its finger,
    the two roll on each other and fall at 2/3 g (hand-derived: T = 0.015
    omega^2, V' = 0.2 g omega, so y-ddot = -2/3 g); Fig. 3(c) has no kernel."""
    from rolldrake.analysis.rigid import kernel_acceleration

    acc, K = kernel_acceleration(load_grasp(MODELS / "grasps" / "fig3b.yaml"), [0.0, -9.81, 0.0])
    assert K.shape[1] == 1
    np.testing.assert_allclose(acc, [0.0, -2 / 3 * 9.81, -65.4, 0.0, -2 / 3 * 9.81, 65.4], atol=1e-9)
    acc, K = kernel_acceleration(load_grasp(MODELS / "grasps" / "fig3c.yaml"), [0.0, -9.81, 0.0])
    assert K.shape[1] == 0 and not acc.any()


def test_rigid_force_prediction_for_fig3a():
    """Fig. 3(a) has no internal force, so its contact forces follow from the
    accelerations alone: the smallest normal force falls as left.y
    accelerates downwards and no pushing force exists at 1 g; without
    gravity no acceleration can be produced (Condition 3 fails)."""
    from rolldrake.analysis.rigid import min_normal_force_needed

    g = load_grasp(MODELS / "grasps" / "fig3a.yaml")
    rest = min_normal_force_needed(g, np.zeros(4), [0.0, -9.81, 0.0])
    down = [min_normal_force_needed(g, np.array([0.0, -a, 0.0, 0.0]), [0.0, -9.81, 0.0]) for a in (1.0, 5.0, 9.81)]
    assert rest > down[0] > down[1] > 0 and down[2] == -np.inf
    # without gravity nothing holds (a) (Condition 3 fails for every direction)
    assert min_normal_force_needed(g, np.array([0.0, 1.0, 0.0, 0.0]), [0.0, 0.0, 0.0]) == -np.inf


def test_series_rows_fail_when_the_signals_differ():
    from rolldrake.simulation.validation.rows import bounded_row, series_row

    t = np.linspace(0, 1, 11)
    assert series_row("x", "n", t, t + 1e-4, tolerance=2e-4, unit="m", contact_model="point").passed
    r = series_row("x", "n", t, 1.1 * t, tolerance=2e-4, unit="m", contact_model="point")
    assert not r.passed and r.error == pytest.approx(0.1) and r.measured == pytest.approx(1.1)
    assert not bounded_row(
        "x", "n", t, t + 0.05, tolerance=np.r_[np.ones(10), 0.01], unit="m", contact_model="point"
    ).passed


def test_staged_files_appear_whole_or_not_at_all(tmp_path):
    from rolldrake.simulation.runs.output import write_staged

    (tmp_path / "a.png").write_text("old")

    def draw(d, fail=False):
        (d / "a.png").write_text("new")
        (d / "b.png").write_text("new")
        if fail:
            raise OSError("disk full")
        return ["a.png", "b.png"]

    with pytest.raises(OSError):
        write_staged(tmp_path, lambda d: draw(d, fail=True))
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"] and (tmp_path / "a.png").read_text() == "old"
    assert write_staged(tmp_path, draw) == ["a.png", "b.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png"]
    assert (tmp_path / "a.png").read_text() == "new"


def test_validate_refuses_a_file_as_out(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    proc = subprocess.run(
        [sys.executable, "-m", "rolldrake", "validate", "--quick", "--out", str(f)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "--out" in proc.stderr and "Traceback" not in proc.stderr
