"""Any planar grasp in simulation: generated hands, hand files with three-link
fingers, the starting state, zeta_d from moves, refusal of grasps failing a
condition, and identical results from two simulators of one diagram."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import GRASPS, ROOT

from rolldrake.analysis import load_grasp
from rolldrake.simulation.plant.generated_hand import GeneratedHand, hand_measures
from rolldrake.simulation.plant.hand_design import bent_finger
from rolldrake.simulation.plant.initial import object_poses
from rolldrake.simulation.runs.builders import minimum_jerk_moves
from rolldrake.simulation.runs.tracking import (
    initial_plant_state,
    make_simulator,
    make_tracking_diagram,
    simulate_tracking,
)
from rolldrake.simulation.scenario import Move, Scenario, load_scenario


def test_hand_fig3c_sdf_is_a_generated_design():
    """hand_fig3c.sdf is the fixed shape the generator had before the hand
    design (`hand_design.bent_finger`) with a 60 deg bend and a pad as long as
    the links, the middle of the pad on the object: same bases."""
    sdf = make_tracking_diagram(load_scenario(), None)
    g = load_grasp(GRASPS / "fig3c.yaml")
    for f, fc in zip(sdf.hand.fingers, g.finger_contacts):
        ob = g.objects[fc.object]
        d = bent_finger(fc.finger, ob.position + ob.radius * fc.direction, -fc.direction, 0.1, 0.1, 2, 60.0, False)
        yaw = np.angle(np.exp(1j * (d.a[0] - d.q[0])))
        assert np.allclose(f.base, [*d.o[0], yaw], atol=1e-8), f.name
        assert np.allclose(f.q_nominal, d.q, atol=1e-9)
        assert np.allclose(f.pad, (0.0, 0.1))


@pytest.mark.parametrize(
    "grasp,joints", [("fig3c", 2), ("fig3c", 3), ("disc3", 2), ("disc3", 3), ("chain3", 2), ("chain3", 3)]
)
def test_generated_hands_keep_clear_over_the_envelope_and_touch_where_designed(grasp, joints):
    """The hand `track --grasp` generates for the shipped grasps: over the
    default envelope every gap is at least the clearance and J_F is far from
    singular; at the start each pad touches at its designed contact."""
    from rolldrake.simulation.plant.generated_hand import envelope_motion
    from rolldrake.simulation.runs.builders import generated_designs

    g = load_grasp(GRASPS / f"{grasp}.yaml")
    gen = GeneratedHand(joints=joints)
    sc = Scenario(grasp=str(GRASPS / f"{grasp}.yaml"), generated_hand=gen)
    designs = generated_designs(sc, g)
    ts = make_tracking_diagram(sc, None)
    m = hand_measures(designs, g, gen, envelope_motion(g, gen, ts.zeta, ts.zeta_nominal, ts.report.motion.B))
    assert m["follows_motion"] and m["min_clearance_mm"] >= m["clearance_required_mm"]
    assert m["min_sigma_over_reach"] >= gen.min_sigma
    geom = ts.estimator.geometry(initial_plant_state(ts, sc))
    assert np.allclose(geom.pad_s, [d.contact for d in designs], atol=1e-9)  # the plant's pads are the designs'
    assert all(f.s == joints for f in ts.hand.fingers)


def test_crowded_grasp_is_refused_with_the_finger_named(tmp_path):
    """Two fingers 10 deg apart on one disc cannot both be placed."""
    p = tmp_path / "crowded.yaml"
    p.write_text(
        "dimension: 2\nfriction: 0.5\nobjects:\n  - {name: d, radius: 0.1, mass: 1.0, position: [0, 0]}\n"
        "finger_contacts:\n  - {finger: a, object: d, angle_deg: 0}\n  - {finger: b, object: d, angle_deg: 10}\n"
        "  - {finger: c, object: d, angle_deg: 130}\n  - {finger: e, object: d, angle_deg: 250}\n"
    )
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "track", "--grasp", str(p), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    lines = [ln for ln in out.stderr.strip().splitlines() if not ln.startswith("INFO:drake")]
    assert out.returncode == 2 and len(lines) == 1, out.stderr
    assert "generated_hand: finger " in lines[0] and "mm clearance" in lines[0], lines


def test_three_link_hand_file_tracks(tmp_path):
    """A hand given as an SDF file with three-link fingers (models/finger3.sdf
    welded where the fixed shape `bent_finger` with a 60 deg bend puts its
    bases: pad 0.1 m, nominal (0, -30, -30) deg) tracks a 5 mm move, as the
    generated hand does (before the hand design this was the generated hand
    itself; the exported generated hand's agreement with the generated one is
    tests/test_hand_file.py's)."""
    grasp = GRASPS / "disc3.yaml"
    g = load_grasp(grasp)
    designs = []
    for fc in g.finger_contacts:
        ob = g.objects[fc.object]
        P = ob.position + ob.radius * fc.direction
        designs.append(bent_finger(fc.finger, P, -fc.direction, 0.1, 0.1, 3, 60.0, False))
    parts = []
    for d in designs:
        yaw = d.a[0] - d.q[0]
        parts.append(
            f"<include><uri>package://rolldrake/finger3.sdf</uri><name>{d.name}</name><pose>{d.o[0][0]:.12f} "
            f"{d.o[0][1]:.12f} 0 0 0 {yaw:.12f}</pose></include>"
            f'<joint name="{d.name}_weld" type="fixed"><parent>world</parent><child>{d.name}::base</child></joint>'
        )
    hand = tmp_path / "hand3.sdf"
    hand.write_text(f'<?xml version="1.0"?><sdf version="1.9"><model name="hand">{"".join(parts)}</model></sdf>')
    moves = [Move("disc.y", 0.005, 0.0, 0.3)]
    runs = []
    for h in (str(hand), ""):
        sc = Scenario(grasp=str(grasp), hand=h, generated_hand=GeneratedHand(joints=3), moves=moves, duration=0.3)
        ts = make_tracking_diagram(sc, None)
        r = simulate_tracking(ts, sc, progress=False)
        assert r.failure is None
        assert all(f.s == 3 for f in ts.hand.fingers)
        runs.append(r.log["zeta"] - r.log["zeta_d"])
    # both follow the 5 mm move; with the earlier generated hand (this very
    # hand file's shape) the two runs differed by 3.5e-5 m at most; now two
    # different hands: each within 1e-4 m and 1e-3 rad of zeta_d throughout
    for err in runs:
        assert np.abs(err[:, :2]).max() < 1e-4 and np.abs(err[:, 2]).max() < 1e-3


def test_two_simulators_of_one_diagram_give_identical_results():
    """Per-run data lives in the Context: a second simulator of the same
    diagram, after a first ran, repeats it exactly."""
    sc = load_scenario()
    sc.duration = 0.2
    ts = make_tracking_diagram(sc, None)
    logs = []
    for _ in range(2):
        sim = make_simulator(ts, sc)
        sim.AdvanceTo(sc.duration)
        logs.append(ts.loggers["state"].FindLog(sim.get_context()).data().copy())
    assert logs[0].shape == logs[1].shape and np.array_equal(logs[0], logs[1])
    # and interleaved: two live simulators stepped in turn
    a, b = make_simulator(ts, sc), make_simulator(ts, sc)
    for t in np.arange(0.02, 0.2 + 1e-9, 0.02):
        a.AdvanceTo(t)
        b.AdvanceTo(t)
    xa = ts.loggers["state"].FindLog(a.get_context()).data()
    xb = ts.loggers["state"].FindLog(b.get_context()).data()
    n = min(xa.shape[1], logs[0].shape[1])  # AdvanceTo in steps may log one more sample at the last stop
    assert np.array_equal(xa, xb) and n >= 25 and np.array_equal(xa[:, :n], logs[0][:, :n])


def test_object_poses_keep_contacts_and_hit_zeta():
    g = load_grasp(GRASPS / "chain3.yaml")
    zeta = ("d0.x", "d0.y", "d0.phi", "d1.y", "d2.y")
    target = np.array([-0.2 + 0.003, -0.002, 0.05, 0.004, -0.003])
    p = object_poses(g, zeta, target).reshape(3, 3)
    for a, b in ((0, 1), (1, 2)):
        assert np.isclose(np.linalg.norm(p[a, :2] - p[b, :2]), 0.2, atol=1e-12)
    assert np.allclose([p[0, 0], p[0, 1], p[0, 2], p[1, 1], p[2, 1]], target, atol=1e-12)
    # the free coordinates stay where they were (0): they pass through a linear solve, so round-off
    # of order eps * |target| (1e-35 seen) is allowed, far below any real drift (1e-6 rad)
    assert abs(p[1, 2]) < 1e-12 and abs(p[2, 2]) < 1e-12
    # Fig. 6: x_B2 follows from the contact, phi_B2 = 0
    g = load_grasp(GRASPS / "fig3c.yaml")
    p = object_poses(g, ("left.x", "left.y", "left.phi", "right.y"), np.array([-0.096, -0.004, 0.04, 0.004]))
    assert np.isclose(p[3], -0.096 + np.sqrt(0.2**2 - 0.008**2)) and p[5] == 0.0


def test_minimum_jerk_moves_are_exact():
    """Two overlapping moves of one component and one of another: values,
    rates and accelerations of the piecewise quintic against the formula."""
    moves = [Move("a", 0.02, 0.1, 0.6), Move("a", -0.01, 0.4, 1.2), Move("b", 0.3, 0.0, 1.0)]
    traj = minimum_jerk_moves(np.array([1.0, 2.0]), ("a", "b"), moves, 1.5)

    def s(x):
        x = np.clip(x, 0, 1)
        return 10 * x**3 - 15 * x**4 + 6 * x**5, (30 * x**2 - 60 * x**3 + 30 * x**4), (60 * x - 180 * x**2 + 120 * x**3)

    for t in np.linspace(0, 2.0, 57):
        want = np.array([1.0, 2.0]), np.zeros(2), np.zeros(2)
        for mv in moves:
            c = 0 if mv.zeta == "a" else 1
            T = mv.end - mv.start
            v, d, dd = s((t - mv.start) / T)
            inside = mv.start < t < mv.end
            want[0][c] += mv.delta * v
            want[1][c] += mv.delta * d / T * inside
            want[2][c] += mv.delta * dd / T**2 * inside
        assert np.allclose(traj.value(t).ravel(), want[0], atol=1e-12)
        assert np.allclose(traj.EvalDerivative(t, 1).ravel(), want[1], atol=1e-9)
        assert np.allclose(traj.EvalDerivative(t, 2).ravel(), want[2], atol=1e-7)


@pytest.mark.parametrize(
    "grasp,joints,moves",
    [
        ("disc3", 2, ["disc.x=0.01", "disc.phi=0.1"]),
        ("fig3c", 2, ["left.phi=0.05", "right.y=0.01"]),
        ("chain3", 2, ["d1.y=0.005"]),
        ("disc3", 3, ["disc.y=0.01"]),
    ],
)
def test_short_runs_of_new_grasps_track(tmp_path, grasp, joints, moves):
    """rolldrake track --grasp FILE --move ...: 0.5 s of a 1 s move, no
    failure, every contact kept, the error well under the move."""
    args = [
        sys.executable,
        "-m",
        "rolldrake",
        "track",
        "--grasp",
        str(GRASPS / f"{grasp}.yaml"),
        "--joints",
        str(joints),
        "--duration",
        "0.5",
        "--out",
        str(tmp_path),
    ]
    for mv in moves:
        args += ["--move", mv]
    out = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    log = np.load(tmp_path / "log.npz")
    assert log["t"][-1] >= 0.5 - 1e-9
    assert np.all(log["f_normal"][log["t"] > 0.02] > 0.5)
    err = np.abs(log["zeta"][-1] - log["zeta_d"][-1])
    for mv in moves:
        name, delta = mv.split("=")
        k = list(log["zeta_names"]).index(name)
        assert abs(log["zeta_d"][-1, k] - log["zeta_d"][0, k]) > 0.4 * abs(float(delta))  # it is moving
        assert err[k] < 0.05 * abs(float(delta))


def test_unknown_move_name_lists_the_valid_names(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "track", "--grasp", str(GRASPS / "disc3.yaml")]
        + ["--move", "disc.q=0.1", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "error: --move disc.q=0.1: unknown zeta component 'disc.q' (valid: disc.x, disc.y, disc.phi)"
    ]
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "track", "--move", "right.y", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        "error: --move: expected NAME=DELTA with a finite number, got 'right.y'"
    ]


@pytest.mark.parametrize(
    "grasp,condition,failure",
    [("fig3a", "Condition 3 fails", "contact lost at t = 0.02"), ("fig3b", "Condition 1 fails", "")],
)
def test_failing_grasps_refused_then_forced(tmp_path, grasp, condition, failure):
    """Refused with the condition named (exit 2); with --force the run goes
    ahead, logs kept. Without gravity Fig. 3(a) has no internal force (I_I =
    0) to hold its discs with, so every contact goes slack at once and the
    run ends by saying so (exit 1); Fig. 3(b)'s discs roll along Ker L (the
    fingers do not hold them vertically): with the fixed-shape hand they slid
    out between the pads within 0.5 s (exit 1); the designed hand's pads hold
    them longer, and in 0.5 s the left disc has rolled down and the right up
    (measured: -0.52 and +0.50 mm)."""
    p = tmp_path / "s.yaml"
    p.write_text(f"grasp: {GRASPS / (grasp + '.yaml')}\n" + ("gravity: [0, 0, 0]\n" if grasp == "fig3a" else ""))
    base = [
        sys.executable,
        "-m",
        "rolldrake",
        "track",
        "--scenario",
        str(p),
        "--duration",
        "0.5",
        "--out",
        str(tmp_path / "o"),
    ]
    out = subprocess.run(base, capture_output=True, text=True, cwd=ROOT)
    lines = [ln for ln in out.stderr.strip().splitlines() if not ln.startswith("INFO:drake")]
    assert out.returncode == 2 and len(lines) == 1 and condition in lines[0] and "--force" in lines[0]
    out = subprocess.run(base + ["--force"], capture_output=True, text=True, cwd=ROOT)
    assert "Traceback" not in out.stderr
    if failure:
        assert out.returncode == 1 and f"FAILED: {failure}" in out.stderr, out.stderr
    else:  # the Ker L mode: the discs roll vertically in opposite directions
        e = __import__("json").loads((tmp_path / "o" / "summary.json").read_text())["final_error"]
        # opposite and equal (the mode's shape, measured 1.8e-5 m each in 0.5 s with the designed hand), and
        # ten times the position error of a grasp whose fingers determine the objects (Fig. 6: ~1e-6 m)
        assert e["left.y"] < -1e-5 and e["right.y"] > 1e-5, e
        assert abs(e["left.y"] + e["right.y"]) < 0.1 * abs(e["left.y"]), e
    assert (tmp_path / "o" / "log.npz").is_file() and (tmp_path / "o" / "tracking.png").is_file()


def test_generated_hand_starts_from_an_initial_error(tmp_path):
    """The Fig. 6 initial error on a generated hand: the pads are placed by
    inverse kinematics away from the nominal posture (a 90 deg elbow made
    this singular: its first link lies along the pad normal)."""
    sc = Scenario(
        grasp=str(GRASPS / "fig3c.yaml"),
        initial_error=load_scenario().initial_error,
        moves=load_scenario().moves,
        duration=0.3,
    )
    ts = make_tracking_diagram(sc, None)
    r = simulate_tracking(ts, sc, progress=False)
    assert r.failure is None
    assert np.allclose(r.log["zeta"][0] - r.log["zeta_d"][0], [0.004, -0.004, 0.04, 0.004], atol=2e-4)


def test_finger_named_like_an_object(tmp_path):
    p = tmp_path / "g.yaml"
    p.write_text((GRASPS / "fig3c.yaml").read_text().replace("finger: f1", "finger: left"))
    sc = Scenario(grasp=str(p), duration=0.05)
    ts = make_tracking_diagram(sc, None)
    assert [f.name for f in ts.hand.fingers] == ["left", "f2", "f3", "f4"]
    assert simulate_tracking(ts, sc, progress=False).failure is None


def test_joints_flag_means_a_generated_hand(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "track", "--joints", "3", "--hand", "x.sdf"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        "error: --joints: sets the fingers of a generated hand; --hand names a hand file"
    ]
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "track", "--joints", "3", "--duration", "0.05", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr
    assert (
        __import__("json").loads((tmp_path / "summary.json").read_text())["hand"] == "generated (3 joints per finger)"
    )


def test_small_light_discs_track_with_the_plain_default_sampling():
    """Section IX's discs (1 cm, 10 g) with a generated hand: Scenario()'s
    plain default evaluates eq. 25 at every plant step and the run tracks;
    with the designed hand it tracks sampled at 250 Hz as well (the earlier
    fixed-shape hand diverged there at 1.0 s, docs/decisions/sampling.md)."""
    sc = Scenario(grasp=str(GRASPS / "sec9.yaml"), moves=[Move("right.y", 0.001, 0.0, 1.0)], duration=0.2)
    assert sc.control_period == 0.0  # exact: a default value, not computed
    r = simulate_tracking(make_tracking_diagram(sc, None), sc, progress=False)
    assert r.failure is None
    assert max(abs(e) for n, e in r.summary["final_error"].items() if not n.endswith("phi")) < 1e-4
    assert abs(r.summary["final_error"]["left.phi"]) < 2e-3
    sc.control_period, sc.duration = 0.004, 1.5
    r = simulate_tracking(make_tracking_diagram(sc, None), sc, progress=False)
    assert r.failure is None  # measured: positions within 1.2e-6 m, left.phi 6e-5 rad at 1.5 s
    assert max(abs(e) for n, e in r.summary["final_error"].items() if not n.endswith("phi")) < 1e-5
    assert abs(r.summary["final_error"]["left.phi"]) < 1e-3


def test_the_default_squeeze_scales_with_the_objects():
    """Scenario()'s squeeze is MIN_NORMAL_PER_KG times the heaviest object's
    mass: 4 N for Fig. 3(c)'s 1 kg discs, 0.04 N for Section IX's 10 g ones,
    which then follow a 1 mm move and hold it; with Fig. 3(c)'s 4 N the
    designed hand still holds them for 3.2 s, but left.phi ends more than ten
    times further off (docs/decisions/sampling.md)."""
    from rolldrake.simulation.scenario import MIN_NORMAL_PER_KG

    assert Scenario().internal_force.min_normal_for(load_grasp(GRASPS / "fig3c.yaml")) == 4.0 == MIN_NORMAL_PER_KG
    sc = Scenario(grasp=str(GRASPS / "sec9.yaml"), moves=[Move("right.y", 0.001, 0.0, 1.0)], duration=3.2)
    assert sc.internal_force.min_normal_for(load_grasp(GRASPS / "sec9.yaml")) == pytest.approx(0.04)
    r = simulate_tracking(make_tracking_diagram(sc, None), sc, progress=False)
    assert r.failure is None
    assert max(abs(e) for n, e in r.summary["final_error"].items() if not n.endswith("phi")) < 2e-5
    assert abs(r.summary["final_error"]["left.phi"]) < 1e-3
    phi_default = abs(r.summary["final_error"]["left.phi"])
    sc.internal_force.min_normal = 4.0
    r = simulate_tracking(make_tracking_diagram(sc, None), sc, progress=False)
    assert r.failure is None
    # measured 1.1e-2 rad against under 1e-3 with the default squeeze: the squeeze must scale with the objects
    assert abs(r.summary["final_error"]["left.phi"]) > 10 * phi_default
