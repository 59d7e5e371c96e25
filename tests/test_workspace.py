"""The workspace check before a run (rolldrake/simulation/plant/workspace.py,
reach.py; docs/decisions/workspace-check.md): hand-derived paths of a
two-link finger under a rolling disc, the objects rolling on each other,
Fig. 6 moves refused by `rolldrake track` (and simulated with --force), the
reachable ranges against the check, and the shipped scenarios passing it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from rolldrake.analysis.grasp import grasp_from_dict
from rolldrake.cli import main
from rolldrake.inputs.errors import InputError
from rolldrake.inputs.paths import MODELS
from rolldrake.simulation.plant import workspace as ws
from rolldrake.simulation.plant.hand import Hand, PlanarFinger
from rolldrake.simulation.plant.reach import RANGE_RESOLUTION, reachable_limits, reachable_range
from rolldrake.simulation.runs import tracking
from rolldrake.simulation.runs.builders import add_plant_with_hand_and_objects, load_run_grasp, minimum_jerk_moves
from rolldrake.simulation.runs.experiment import load_experiment
from rolldrake.simulation.scenario import Move, ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]

# --- a hand-derived case: one disc (r = 0.02 m) on the pad of a two-link finger ---------------------------
# Joint 1 at b = (-0.05, -0.12), link 1 of L1 = 0.1 m, the distal frame at joint 2 (the pad starts there and
# runs 0.1 m along the distal x axis). At q = (90, -90) deg the pad is horizontal with joint 2 at (-0.05, -0.02),
# so the disc at the origin touches it 0.05 m along (s_0), from below (contact angle -90 deg).
R, L1, B = 0.02, 0.1, np.array([-0.05, -0.12])


def _one_finger(q_lower=(0.0, -np.pi + 0.2), q_upper=(np.pi, -0.2)):
    finger = PlanarFinger(
        name="f1",
        joints=("j1", "j2"),
        q=np.array([3, 4]),
        v=np.array([3, 4]),
        base=np.array([B[0], B[1], 0.0]),
        links=np.array([[L1, 0.0, 0.0], [0.0, 0.0, 0.0]]),
        distal=None,
        pad=(0.0, 0.1),
        q_lower=np.array(q_lower, float),
        q_upper=np.array(q_upper, float),
    )
    grasp = grasp_from_dict(
        {
            "dimension": 2,
            "friction": 0.5,
            "objects": [{"name": "disc", "radius": R, "mass": 0.1, "position": [0.0, 0.0]}],
            "finger_contacts": [{"finger": "f1", "object": "disc", "angle_deg": -90}],
        }
    )
    return Hand((finger,), (), np.array([3, 4])), grasp


ZETA = ("disc.x", "disc.y", "disc.phi")


def test_start_is_the_runs_starting_posture_and_rolling_along_a_still_pad_keeps_the_finger_still():
    """Sample 0 is initial_state's pose (q = (90, -90) deg, s_0 = 0.05 m). The
    disc rolling along the pad (x by d, phi by -d/R: s - s_0 = -R (dphi -
    dtheta) with dtheta = 0) leaves the pad where it is: the finger does
    not move and the contact travels d = 0.03 m along the pad."""
    hand, grasp = _one_finger()
    d = 0.03
    moves = [Move("disc.x", d, 0.0, 1.0), Move("disc.phi", -d / R, 0.0, 1.0)]
    rep = ws.check_workspace(hand, grasp, ZETA, np.zeros(3), moves, 1.0)
    f = rep.fingers[0]
    assert np.allclose(f.q[0], [np.pi / 2, -np.pi / 2], atol=1e-9)  # the IK's tolerance, 1e-12 in its residual
    assert np.allclose(f.q, f.q[0], atol=1e-8)  # Newton's tolerance on the residual (PATH_TOL), far below 1e-8
    x = np.array([ws.zeta_desired(np.zeros(3), ZETA, moves, t)[0] for t in rep.t])
    assert np.allclose(f.s, 0.05 + x, atol=1e-9)
    assert ws.refusal(rep, moves) is None


def test_a_contact_rolling_past_the_pads_end_is_refused_at_the_sample_that_leaves_it():
    """The same rolling by d = 0.06 m: the contact passes the pad's end (0.1 m)
    where the minimum-jerk profile reaches 0.05 / 0.06; the refusal names the
    first sample past it, the move and the finger."""
    hand, grasp = _one_finger()
    d = 0.06
    moves = [Move("disc.x", d, 0.0, 1.0), Move("disc.phi", -d / R, 0.0, 1.0)]
    rep = ws.check_workspace(hand, grasp, ZETA, np.zeros(3), moves, 1.0)
    t = rep.t[np.flatnonzero(d * (10 * rep.t**3 - 15 * rep.t**4 + 6 * rep.t**5) > 0.05)[0]]
    why = ws.refusal(rep, moves)
    assert why.startswith(f"moves[1] (disc.phi by {-d / R:+.3g} rad at t = {t:.3g} s): finger f1: the contact point")
    assert "runs off the pad" in why and "past its upper end" in why


def _theta_star_case(theta):
    """Hand-derived: the disc raised by d (phi held) tilts the pad to theta.
    Rolling: s = s_0 + R theta; tangency: joint 2 = c - R n - s e; |joint 2 -
    b| = L1 gives d = w_y + sqrt(L1^2 - w_x^2), w = b + R n + (s_0 + R theta) e
    (the root with d = 0 at theta = 0), and q = (angle of joint 2 - b, theta - q1)."""
    e, n = np.array([np.cos(theta), np.sin(theta)]), np.array([-np.sin(theta), np.cos(theta)])
    w = B + R * n + (0.05 + R * theta) * e
    d = w[1] + np.sqrt(L1**2 - w[0] ** 2)
    j2 = np.array([0.0, d]) - R * n - (0.05 + R * theta) * e
    q1 = np.arctan2(j2[1] - B[1], j2[0] - B[0])
    return d, np.array([q1, theta - q1])


def test_finger_path_matches_the_closed_form_of_a_raised_disc():
    hand, grasp = _one_finger()
    for theta in (0.1, 0.3, -0.2):
        d, q_want = _theta_star_case(theta)
        t, p_B = ws.motion_samples(grasp, ZETA, np.zeros(3), [Move("disc.y", d, 0.0, 1.0)], 1.0)
        q = ws.finger_path(hand.fingers[0], grasp, 0, p_B, hand.fingers[0].q_nominal)
        assert np.allclose(q[-1], q_want, atol=1e-8), theta  # Newton's residual 1e-11; the closed form is exact


def test_a_joint_limit_crossed_where_the_closed_form_says():
    """Joint j2's upper limit put at its angle for theta = 0.3 rad (d* from the
    closed form): a move of 0.99 d* passes, 1.01 d* is refused naming j2's
    upper limit, and reachable_range finds d* within its resolution."""
    d, q_star = _theta_star_case(0.3)
    hand, grasp = _one_finger()
    q0 = hand.fingers[0].q_nominal
    assert q_star[1] > q0[1]  # j2 opens as the disc rises: its upper limit is met
    hand, grasp = _one_finger(q_upper=(np.pi, q_star[1]))
    ok = ws.check_workspace(hand, grasp, ZETA, np.zeros(3), [Move("disc.y", 0.99 * d, 0.0, 1.0)], 1.0)
    assert ws.refusal(ok, [Move("disc.y", 0.99 * d)]) is None
    moves = [Move("disc.y", 1.01 * d, 0.0, 1.0)]
    why = ws.refusal(ws.check_workspace(hand, grasp, ZETA, np.zeros(3), moves, 1.0), moves)
    assert why.startswith(f"moves[0] (disc.y by {1.01 * d:+.3g} m at t = ")
    assert why.endswith(f"finger f1: joint j2 reaches its upper limit ({np.degrees(q_star[1]):.1f} deg)")
    lo, hi, _, why_hi = reachable_limits(hand, grasp, ZETA, np.zeros(3), "disc.y")
    assert abs(hi - d) <= 2 * RANGE_RESOLUTION["length"]  # the bisection stops within the resolution
    assert why_hi == "finger f1 joint j2"


def test_zeta_desired_is_the_runs_minimum_jerk_trajectory():
    moves = [Move("a", 0.02, 0.1, 0.6), Move("a", -0.01, 0.4, 1.2), Move("b", 0.3, 0.0, 1.0)]
    traj = minimum_jerk_moves(np.array([1.0, 2.0]), ("a", "b"), moves, 1.5)
    for t in np.linspace(0.0, 1.5, 31):
        assert np.allclose(ws.zeta_desired([1.0, 2.0], ("a", "b"), moves, t), traj.value(t)[:, 0], atol=1e-12)


# --- Fig. 6 ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fig6():
    sc = load_scenario()
    grasp, report = load_run_grasp(sc)
    _, _, hand = add_plant_with_hand_and_objects(DiagramBuilder(), sc, grasp)
    zeta = report.motion.zeta
    zn = report.motion.E_B @ np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    return sc, hand, grasp, zeta, zn


def test_the_discs_roll_on_each_other(fig6):
    """right.y up by 0.01 m with the left disc held: the contact normal turns
    by dbeta = asin(0.01 / 0.2) and rolling without slip between the equal
    discs turns the right one by 2 dbeta (object_poses alone would leave it at 0)."""
    sc, hand, grasp, zeta, zn = fig6
    t, p_B = ws.motion_samples(grasp, zeta, zn, sc.moves, sc.duration)
    assert np.allclose(p_B[-1, :3], [-0.1, 0.0, 0.0], atol=1e-12)  # held by zeta; Newton to 1e-13
    assert p_B[-1, 5] == pytest.approx(2 * np.arcsin(0.01 / 0.2), abs=1e-10)


def test_the_start_with_its_initial_error_is_the_runs_starting_state(fig6):
    sc, hand, grasp, zeta, zn = fig6
    err = [sc.initial_error.get(z, 0.0) for z in zeta]
    rep = ws.check_workspace(hand, grasp, zeta, zn, sc.moves, sc.duration, err)
    ts = tracking.make_tracking_diagram(sc, None)
    x0 = tracking.initial_plant_state(ts, sc)
    assert np.allclose(rep.p_B[0], x0[ts.hand.object_q], atol=1e-12)  # the same object_poses call
    assert np.allclose(np.concatenate([f.q[0] for f in rep.fingers]), x0[ts.hand.finger_q], atol=1e-9)  # IK
    assert rep.settle == 20 and np.allclose(rep.p_B[20, :3], [-0.1, 0.0, 0.0], atol=1e-12)


def _track(args, capsys):
    code = main(["track", *args])
    return code, capsys.readouterr().err.strip().splitlines()


def test_track_refuses_a_fig6_move_too_large_and_force_simulates_it(tmp_path, capsys, monkeypatch):
    code, err = _track(["--move", "right.y=0.02", "--out", str(tmp_path)], capsys)
    assert code == 2 and len(err) == 1, err
    assert re.fullmatch(
        r"error: .*fig6\.yaml: moves\[0\] \(right\.y by \+0\.02 m at t = 0\.6\d* s\): finger f3: out of reach "
        r"\(the pad cannot stay tangent to its object and roll on it any further, .*\); --force simulates it anyway",
        err[0],
    ), err[0]
    code, err = _track(["--move", "right.y=-0.05", "--out", str(tmp_path)], capsys)
    assert code == 2 and "finger f3: the contact point runs off the pad" in err[0], err

    class Reached(InputError):
        pass

    def simulate(ts, sc, *a, **k):
        raise Reached("the simulation was reached")

    monkeypatch.setattr(tracking, "simulate_tracking", simulate)
    code, err = _track(["--move", "right.y=0.02", "--force", "--out", str(tmp_path)], capsys)
    assert (code, err) == (2, ["error: the simulation was reached"])


def test_reachable_ranges_agree_with_the_check(fig6):
    """A move just inside each end of right.y's range passes the check (from
    the scenario's start, as the run's), just outside is refused. 'Just': 5
    times the search's resolution, the continuation's residual being far below."""
    sc, hand, grasp, zeta, zn = fig6
    err = [sc.initial_error.get(z, 0.0) for z in zeta]
    lo, hi = reachable_range(hand, grasp, zeta, zn, "right.y", err)
    assert lo < 0.0 < 0.01 < hi  # the Fig. 6 move is inside
    eps = 5 * RANGE_RESOLUTION["length"]
    for delta, passes in ((hi - eps, True), (hi + eps, False), (lo + eps, True), (lo - eps, False)):
        moves = [Move("right.y", delta, 0.0, 1.0)]
        rep = ws.check_workspace(hand, grasp, zeta, zn, moves, 1.0, err)
        assert (ws.refusal(rep, moves) is None) == passes, (delta, ws.refusal(rep, moves))


def test_the_ranges_printed_in_the_how_to_are_the_current_ones(capsys, monkeypatch):
    """`rolldrake track --ranges` on Fig. 6: a heading and one line per zeta
    component, exit 0; docs/how-to/track.md shows exactly this output."""
    monkeypatch.chdir(ROOT)  # the heading names the file as given
    assert main(["track", "--ranges", "--scenario", "models/scenarios/fig6.yaml"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 5 and [line.split(":")[0] for line in out[1:]] == ["left.x", "left.y", "left.phi", "right.y"]
    assert "\n".join(out) in (ROOT / "docs" / "how-to" / "track.md").read_text()


@pytest.mark.parametrize("name", ["fig6.yaml", "fig6_hold.yaml", "sec9.yaml"])
def test_the_shipped_scenarios_pass_the_check(name):
    path = MODELS / "scenarios" / name
    sc = load_experiment(path) if name == "sec9.yaml" else load_scenario(path)
    grasp, report = load_run_grasp(sc)
    _, _, hand = add_plant_with_hand_and_objects(DiagramBuilder(), sc, grasp)
    zn = report.motion.E_B @ np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    rep = tracking.require_workspace(sc, hand, grasp, report.motion.zeta, zn)  # raises when refused
    for f in rep.summary().values():
        assert f["min_singularity"] > 2 * ws.SINGULAR_RATIO and f["min_joint_margin"] > 0.5  # rad: far inside


def test_a_refused_scenario_is_one_scenario_error(fig6):
    sc, hand, grasp, zeta, zn = fig6
    sc = load_scenario()
    sc.moves = [Move("left.phi", -0.3, 0.0, 1.0)]
    with pytest.raises(ScenarioError, match=r"^.*fig6\.yaml: moves\[0\] \(left\.phi by -0\.3 rad at t = .*; --force"):
        tracking.require_workspace(sc, hand, grasp, zeta, zn)


@pytest.fixture(scope="module")
def sec9():
    sc = load_experiment()
    grasp, report = load_run_grasp(sc)
    _, _, hand = add_plant_with_hand_and_objects(DiagramBuilder(), sc, grasp)
    zn = report.motion.E_B @ np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    return sc, hand, grasp, report.motion.zeta, zn


def test_a_redundant_finger_keeps_its_contact_and_is_nearest_its_start_posture(sec9):
    """Section IX's three-joint f3 along the y_B2 rise: at every sample the
    pad is tangent and rolled (residual at Newton's tolerance) and the
    posture is the nearest to the starting one among the solutions (no
    component of q_0 - q in the null space of the constraint Jacobian), as
    the run's self-motion term pulls it."""
    sc, hand, grasp, zeta, zn = sec9
    t, p_B = ws.motion_samples(grasp, zeta, zn, sc.moves, sc.duration)
    f, j = hand.fingers[2], 2
    q = ws.finger_path(f, grasp, j, p_B, f.q_nominal)
    _, ref = ws.start_posture(f, grasp, j, p_B[0], f.q_nominal)
    i = grasp.finger_contacts[j].object
    assert np.abs(q[-1] - q[0]).max() > 0.1  # rad: the finger does move
    for k in range(len(t)):
        target = (p_B[k, 3 * i : 3 * i + 2], grasp.objects[i].radius, p_B[k, 3 * i + 2], *ref)
        assert np.abs(ws._residual(f, q[k], *target)).max() < 1e-9  # _newton's acceptance
        J = ws._jacobian(f, q[k], *target)
        N = np.eye(3) - J.T @ np.linalg.solve(J @ J.T, J)
        assert np.linalg.norm(N @ (q[0] - q[k])) < 1e-6  # rad: the null-space steps stop below 1e-10 rad a step


def test_experiment_refuses_a_move_the_hand_cannot_make_and_force_runs_it(tmp_path, capsys, monkeypatch):
    text = (MODELS / "scenarios" / "sec9.yaml").read_text().replace("delta: 0.01,", "delta: 0.016,")
    assert "delta: 0.016," in text
    (tmp_path / "big.yaml").write_text(text)
    code = main(["experiment", "--scenario", str(tmp_path / "big.yaml"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "big.yaml: moves[0] (right.y by +0.016 m at t = " in err[0], err
    assert "finger f3: out of reach" in err[0] and err[0].endswith("--force simulates it anyway"), err

    class Reached(InputError):
        pass

    def simulate(es, sc, *a, **k):
        raise Reached("the simulation was reached")

    import rolldrake.simulation.runs.experiment as experiment

    monkeypatch.setattr(experiment, "simulate_experiment", simulate)
    code = main(["experiment", "--scenario", str(tmp_path / "big.yaml"), "--force", "--out", str(tmp_path / "o")])
    assert (code, capsys.readouterr().err.strip()) == (2, "error: the simulation was reached")
