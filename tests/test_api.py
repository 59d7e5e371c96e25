"""The Python API (rolldrake.api): the runs as functions, checked against the
command line they share their code with, and their results as arrays."""

from __future__ import annotations

import json

import numpy as np
import pytest

import rolldrake
from rolldrake.cli import main
from rolldrake.simulation.scenario import ScenarioError, load_scenario


@pytest.fixture(scope="module")
def short_track():
    return rolldrake.track(moves={"left.x": 0.001}, duration=0.2)


def test_track_gives_what_the_command_gives(short_track, tmp_path):
    assert main(["track", "--move", "left.x=0.001", "--duration", "0.2", "--out", str(tmp_path)]) == 0
    cli = json.loads((tmp_path / "summary.json").read_text())
    api = short_track.summary
    assert short_track.failure is None
    assert api["t_end"] == pytest.approx(cli["t_end"], abs=1e-12)  # the same sample times
    for name, e in cli["final_error"].items():
        # the same deterministic run (one scenario, one solver, one time step): equal to round-off
        assert api["final_error"][name] == pytest.approx(e, rel=1e-9, abs=1e-15), name


def test_frame_holds_the_log(short_track):
    df = short_track.frame()
    log = short_track.log
    assert list(df.index) == pytest.approx(list(log["t"]), abs=0)  # exact: copied, not computed
    for j, name in enumerate(log["zeta_names"]):
        np.testing.assert_array_equal(df[f"zeta[{name}]"].to_numpy(), log["zeta"][:, j])
    k = len(log["contact_names"])
    assert [c for c in df.columns if c.startswith("f_normal[")] == [f"f_normal[{n}]" for n in log["contact_names"]]
    np.testing.assert_array_equal(df["p_B[1,2]"].to_numpy(), log["p_B"][:, 1, 2])
    assert k > 0


def test_plot_and_outputs(short_track, tmp_path):
    png = short_track.plot(tmp_path / "t.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(short_track.write(tmp_path / "out")) == {"log.npz", "summary.json", "tracking.png", "replay.html"}
    assert "meshcat" in short_track.replay_html().lower()


def test_scenario_object_is_not_changed(tmp_path):
    sc = load_scenario("models/scenarios/fig6.yaml")
    before = sc.plant.contact_model
    run = rolldrake.track(sc, duration=0.05, contact="hydroelastic" if before == "point" else "point", replay=False)
    assert sc.plant.contact_model == before
    assert run.summary["contact_model"] != before
    with pytest.raises(RuntimeError, match="no replay"):
        run.replay_html()


def test_bad_input_is_one_line():
    with pytest.raises(ScenarioError) as e:
        rolldrake.track(moves={"bogus": 0.001}, duration=0.05)
    assert "unknown zeta component 'bogus'" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ScenarioError, match="duration"):
        rolldrake.experiment(duration=-1.0, replay=False)


def test_experiment_lift_validate():
    ex = rolldrake.experiment(duration=0.1, replay=False)
    assert ex.failure is None and ex.summary["eq28"]["k"] > 0
    assert ex.frame().shape[0] == len(ex.log["t"])
    lf = rolldrake.lift(duration=0.1, replay=False)
    assert lf.failure is None
    assert rolldrake.api.lifted(lf) is not None  # 0.1 s: the discs are still rising, not at rest
    v = rolldrake.validate(quick=True, topics=["contact_force"])
    assert v.rows and {r.topic for r in v.rows} == {"contact_force"}
    assert len(v.frame()) == len(v.rows) and list(v.frame()["passed"]) == [r.passed for r in v.rows]
