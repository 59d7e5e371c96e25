"""The Drake tracking run: short simulations, the internal-force command,
analysis vs simulation, replay rendering, the committed block diagram."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

import rolldrake
from conftest import ROOT
from rolldrake.hand import resolve
from rolldrake.scenario import load_scenario
from rolldrake.simulation import initial_object_poses, initial_state, make_simulator, make_tracking_diagram, simulate_tracking


def short(**kw):
    sc = load_scenario()
    sc.duration = kw.pop("duration", 0.4)
    for k, v in kw.items():
        setattr(sc, k, v)
    return sc


@pytest.fixture(scope="module")
def point_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("point")
    result = simulate_tracking(short(), out, progress=False)
    return out, result


def test_tracking_converges_with_point_contact(point_run):
    out, result = point_run
    assert result.failure is None
    log = np.load(out / "log.npz")
    err = np.abs(log["zeta"] - log["zeta_d"])
    sc = load_scenario()
    # starts at the scenario's initial error, ends far below it
    assert np.allclose(err[0], np.abs(sc.initial_error), rtol=0.05, atol=2e-4)
    assert np.all(err[-1] < 0.05 * np.abs(sc.initial_error))
    # K_P = 1000, K_V = 20: |error| decays like exp(-10 t); at 0.4 s about 2 %
    assert np.all(err[log["t"] > 0.3].max(axis=0) < 0.1 * np.abs(sc.initial_error))
    summary = json.loads((out / "summary.json").read_text())
    for key in ("final_error", "max_slip_speed", "min_normal_force", "contact_lost", "contact_model", "realtime_factor"):
        assert key in summary
    assert summary["contact_lost"] is False and summary["contact_model"] == "point"
    assert summary["min_normal_force"] > 0.5
    assert summary["max_slip_speed"] < sc.slip_threshold
    for key in ("t", "zeta", "zeta_d", "p_B", "q", "tau", "f_normal", "slip_speed"):
        assert key in log.files
    assert log["p_B"].shape[1:] == (2, 3) and log["f_normal"].shape[1] == 5


def test_objects_roll_on_each_other(point_run):
    """Agreement with the analysis: the simulated object velocities keep the
    rolling constraint between the discs, D_O p_B-dot = 0 (eq. 9). Its
    tangential row is pure rolling; the normal row is non-zero only by the
    compliance of point contact (the squeeze grows, the discs press in)."""
    out, _ = point_run
    log = np.load(out / "log.npz")
    ts = make_tracking_diagram(short(), None)
    nq = ts.plant.num_positions()
    tangential, normal, point_speed = 0.0, 0.0, 0.0
    for k in range(10, len(log["t"]), 10):
        x = np.concatenate([np.zeros(nq), log["v"][k]])
        for d in ts.hand.objects:
            x[d.q : d.q + 3] = log["p_B"][k, ts.hand.objects.index(d)]
        for f, qf in zip(ts.hand.fingers, log["q"][k].reshape(-1, 2)):
            x[list(f.joint_q)] = qf
        g = ts.estimator.geometry(x)
        n = g.n_O[0]
        mismatch = g.D_O @ g.pdot_B
        tangential = max(tangential, abs(mismatch @ np.array([-n[1], n[0]])))
        normal = max(normal, abs(mismatch @ n))
        point_speed = max(point_speed, np.abs(g.D_LB @ g.pdot_B).max())
    assert point_speed > 5e-3  # the contact points do move
    assert tangential < 1e-4  # m/s: rolling, no sliding between the discs
    assert normal < 2e-3


def test_estimator_matches_analysis_at_nominal_pose():
    sc = short()
    ts = make_tracking_diagram(sc, None)
    report = rolldrake.analyze(rolldrake.load_grasp(resolve(sc.grasp)))
    x = initial_state(ts.plant, ts.hand, ts.grasp, {"left": (-0.1, 0, 0), "right": (0.1, 0, 0)})
    g = ts.estimator.geometry(x)
    assert np.allclose(g.D_LB, report.matrices.D_LB, atol=1e-9)
    assert np.allclose(g.D_O, report.matrices.D_O, atol=1e-9)
    assert np.allclose(g.B, report.motion.B, atol=1e-9)
    assert np.allclose(g.pad_s, 0.05, atol=1e-9)  # the hand was built with contact mid-pad


def test_controller_jacobian_equals_plant_jacobian():
    from pydrake.multibody.tree import JacobianWrtVariable

    sc = short()
    ts = make_tracking_diagram(sc, None)
    rng = np.random.default_rng(3)
    x = initial_state(ts.plant, ts.hand, ts.grasp, initial_object_poses(ts, sc))
    x[ts.plant.num_positions() :] = rng.normal(scale=0.5, size=ts.plant.num_velocities())
    geom = ts.estimator.geometry(x)
    J, *_ = ts.controller.terms(x, geom, np.zeros(12))
    plant = ts.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, x)
    W = plant.world_frame()
    for j, f in enumerate(ts.hand.fingers):
        p = np.array([[geom.pad_s[j]], [0.0], [0.0]])
        Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, f.link2.body_frame(), p, W, W)
        assert np.allclose(J[j], Jv[:2, list(f.joint_v)], atol=1e-12)
        X = plant.EvalBodyPoseInWorld(ctx, f.link2)
        assert np.allclose(X.multiply(p[:, 0])[:2], geom.contact_W[j], atol=1e-12)


def test_internal_force_command_keeps_forces_in_cones():
    """At the perturbed start: f_CB = f_0 + N_B k_B from the QP has every finger
    force and the eq. 11 force between the discs inside the margin cones."""
    from rolldrake.contact_map import object_contact_force
    from rolldrake.controller import internal_world

    sc = short()
    ts = make_tracking_diagram(sc, None)
    x = initial_state(ts.plant, ts.hand, ts.grasp, initial_object_poses(ts, sc))
    geom = ts.estimator.geometry(x)
    desired = np.r_[ts.zeta_nominal, np.zeros(8)]
    c = ts.controller
    local = c.internal_force_qp(x, geom, desired)
    assert local is not None
    J, W, F, (M_B, h_B) = c.terms(x, geom, desired)
    f_0 = W.T @ np.linalg.solve(W @ W.T, F)
    assert np.allclose(W @ f_0, F)  # f_0 produces the commanded zeta force
    f_int = internal_world(local, geom.u)
    assert np.allclose(W @ f_int, 0, atol=1e-8)  # internal: produces no zeta force
    f = f_0 + f_int
    mu, fmin, marg = 0.5, sc.internal_force.min_normal, sc.internal_force.friction_margin

    def inside(force, normal):
        fn = force @ normal
        ft = force @ np.array([-normal[1], normal[0]])
        return fn >= fmin - 1e-6 and abs(ft) <= marg * mu * fn + 1e-6

    for j in range(4):
        assert inside(f[2 * j : 2 * j + 2], -geom.u[j]), j
    f_CO = object_contact_force(geom.D_LB, geom.D_O, M_B, f, h_B)
    assert inside(f_CO, geom.n_O[0])
    # without the command the minimum-norm forces f_0 pull on some finger
    assert any((f_0[2 * j : 2 * j + 2] @ -geom.u[j]) < 0 for j in range(4))


def test_no_internal_force_fails_and_keeps_logs(tmp_path):
    """The paper's k_d = 0 with unilateral contacts: the run must say it failed."""
    sc = short(duration=0.3)
    sc.internal_force.mode = "none"
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake.cli", "track", "--scenario", str(_write(tmp_path, sc)), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 1, out.stderr
    assert "FAILED:" in out.stderr and "Traceback" not in out.stderr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["failure"] and summary["t_end"] < 0.3
    assert (tmp_path / "o" / "log.npz").is_file()


def _write(tmp_path, sc):
    from pydrake.common.yaml import yaml_dump_typed

    p = tmp_path / "scenario.yaml"
    p.write_text(yaml_dump_typed(sc))
    return p


def test_bad_scenario_one_line_error(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("kp: [1000, 1000]\n")
    out = subprocess.run([sys.executable, "-m", "rolldrake.cli", "track", "--scenario", str(p)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"error: {p}: kp: expected 4 components (one per zeta), got 2"]
    p.write_text("gains: 3\n")
    out = subprocess.run([sys.executable, "-m", "rolldrake.cli", "track", "--scenario", str(p)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "gains" in out.stderr


def test_qp_period_must_be_a_multiple_of_the_control_period(tmp_path):
    from rolldrake.scenario import ScenarioError

    p = tmp_path / "qp.yaml"
    p.write_text("internal_force: {period: 0.021}\n")
    with pytest.raises(ScenarioError, match=r"qp.yaml: internal_force.period: must be a multiple of control_period \(0.004\), got 0.021$"):
        load_scenario(p)
    p.write_text("internal_force: {period: 0.021}\ncontrol_period: 0.0\n")  # eq. 25 unsampled: the QP has its own event
    assert load_scenario(p).internal_force.period == 0.021


def test_hydroelastic_run_holds_the_grasp(tmp_path):
    sc = short(duration=0.15)
    sc.plant.contact_model = "hydroelastic"
    result = simulate_tracking(sc, tmp_path, progress=False)
    assert result.failure is None
    s = result.summary
    assert s["contact_model"] == "hydroelastic" and s["min_normal_force"] > 0.5


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def test_replay_html_renders_the_scene(point_run, tmp_path):
    """Open replay.html offline in headless Chromium: the discs and pads render."""
    assert CHROMIUM, "chromium is installed by scripts/setup"
    out, _ = point_run
    shot = tmp_path / "replay.png"
    subprocess.run(
        [
            CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={tmp_path / 'profile'}", "--window-size=800,600", "--virtual-time-budget=8000",
            f"--screenshot={shot}", (out / "replay.html").as_uri(),
        ],
        capture_output=True,
        timeout=120,
        check=True,
    )
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)[..., :3]
    blue = (img[..., 2] > 0.6) & (img[..., 0] < 0.35)  # the discs
    orange = (img[..., 0] > 0.7) & (img[..., 2] < 0.3)  # the finger pads
    assert blue.mean() > 0.05, "no disc in the replay"
    assert orange.mean() > 0.002, "no finger pad in the replay"


def test_committed_diagram_matches_code():
    from rolldrake.sim_cli import diagram_dot

    committed = (ROOT / "diagrams" / "tracking.dot").read_text()
    assert diagram_dot(load_scenario()) == committed, "run `rolldrake diagram` and commit diagrams/"


@pytest.mark.parametrize(
    "text,message",
    [
        ("hand: package://rolldrake/nope.sdf\n", "hand/object_model: "),
        ("grasp: package://rolldrake/grasps/fig9.yaml\n", "grasp: the tracking run needs a planar grasp of two discs"),
        ("grasp: package://rolldrake/grasps/fig3a.yaml\n", "does not satisfy Condition 3"),
        ("plant:\n  time_step: 0.0\n", "plant.time_step: the tracking run needs a discrete plant"),
    ],
)
def test_bad_scenario_models_one_line_error(tmp_path, text, message):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake.cli", "track", "--scenario", str(p), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 2
    lines = [ln for ln in out.stderr.strip().splitlines() if not ln.startswith("INFO:drake")]
    assert len(lines) == 1 and lines[0].startswith(f"error: {p}: ") and message in lines[0], out.stderr


def test_simulated_object_contact_force_obeys_eq11():
    """Analysis vs Drake: the force between the discs that the plant computes
    equals eq. 11 evaluated with the finger forces the plant computes
    (gravity in h_B, mid-run while the right disc rises)."""
    from rolldrake.contact_map import object_contact_force

    sc = short()
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    ctx = ts.plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    sim.AdvanceTo(0.5)
    results = ts.plant.get_contact_results_output_port().Eval(ctx)
    geom = ts.estimator.geometry(ts.plant.GetPositionsAndVelocities(ctx))
    discs = [d.body.index() for d in ts.hand.objects]
    pads = {f.link2.index(): j for j, f in enumerate(ts.hand.fingers)}
    f_CB, f_CO = np.zeros(8), None
    for c in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(c)
        a, b, f = info.bodyA_index(), info.bodyB_index(), info.contact_force()[:2]
        if a in pads or b in pads:  # force on the disc
            j = pads.get(a, pads.get(b))
            f_CB[2 * j : 2 * j + 2] = f if b in discs else -f
        else:  # force that the right disc (l) applies to the left disc (i)
            f_CO = f if b == discs[0] else -f
    M_B = np.diag([1.0, 1.0, 0.005] * 2)
    h_B = np.array([0.0, 9.81, 0.0] * 2)
    predicted = object_contact_force(geom.D_LB, geom.D_O, M_B, f_CB, h_B)
    assert f_CO is not None and np.linalg.norm(f_CO) > 5.0
    assert np.allclose(predicted, f_CO, rtol=0.03, atol=0.05), (predicted, f_CO)


def test_diagram_command_writes_dot_and_svg(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake.cli", "diagram", "--out", str(tmp_path)], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    dot = (tmp_path / "tracking.dot").read_text()
    svg = (tmp_path / "tracking.svg").read_text()
    assert dot == (ROOT / "diagrams" / "tracking.dot").read_text()
    assert "<svg" in svg and "eq25_controller" in svg and "zeta_estimator" in svg


def test_sampled_controller_agrees_with_continuous_evaluation():
    """The default 250 Hz zero-order hold of eq. 25 against eq. 25 evaluated
    at every plant step (control_period 0), over the whole 1 s run: the hold
    and the one-plant-step measurement delay (about 3 ms on average) show in
    the transient (measured: at most 11 % of the initial error), and at 1 s the
    two agree to 1.3e-5, far inside the run's 1 mm / 1 mrad."""
    zetas = {}
    for period in (0.004, 0.0):
        sc = short(duration=1.0, control_period=period)
        ts = make_tracking_diagram(sc, None)
        sim = make_simulator(ts, sc)
        sim.AdvanceTo(sc.duration)
        zetas[period] = ts.estimator.zeta_of(ts.loggers["state"].FindLog(sim.get_context()).data())
    diff = np.abs(zetas[0.004] - zetas[0.0])
    assert np.all(diff.max(axis=1) < 0.15 * np.abs(sc.initial_error))
    assert np.all(diff[:, -1] < 3e-5)
