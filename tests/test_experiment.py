"""The Section IX experiment: the eq. 28 map against the plant's own
Jacobians and a finite-difference step, the lag of short runs against the
first-order model of eq. 28, the feed-forward variant, bounded self-motion,
the Drake servo, and the CLI's exit codes."""

from __future__ import annotations

import copy
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from rolldrake.analysis import analyze, load_grasp
from rolldrake.simulation.numerics.reference import Reference
from rolldrake.simulation.plant.generated_hand import GeneratedHand
from rolldrake.simulation.runs.experiment import (
    ExperimentScenario,
    Servo,
    load_experiment,
    make_experiment_diagram,
    simulate_experiment,
)
from rolldrake.simulation.runs.tracking import initial_plant_state
from rolldrake.simulation.scenario import InternalForce, Move
from rolldrake.simulation.systems.velocity_servo import Eq28Gains, eq28


@pytest.fixture(scope="module")
def sec9():
    sc = load_experiment()
    return sc, make_experiment_diagram(sc)


def test_sec9_grasp_passes_conditions_1_and_2_and_reports_3():
    r = analyze(load_grasp(ROOT / "models" / "grasps" / "sec9.yaml"))
    assert (r.I_M, r.I_I, r.condition_1, r.condition_2, r.condition_3) == (4, 2, True, True, True)
    assert r.motion.zeta == ("left.x", "left.y", "left.phi", "right.y")


def _perturbed_state(es, sc, rng):
    """The starting state with the fingers' joints and the objects moved a little."""
    x = initial_plant_state(es, sc).copy()
    x[es.hand.finger_q] += rng.uniform(-0.05, 0.05, es.hand.finger_q.size)
    x[es.hand.object_q] += rng.uniform(-1e-3, 1e-3, es.hand.object_q.size)
    return x


def _other_hand(name):
    """Experiment scenarios on hands other than Section IX's: the Fig. 3(c)
    SDF hand (two joints per finger, J_F square) and a generated three-joint
    hand for one disc held by three fingers."""
    if name == "fig3c":
        return ExperimentScenario(
            grasp="package://rolldrake/grasps/fig3c.yaml",
            hand="package://rolldrake/hand_fig3c.sdf",
            servo=Servo(kp=200.0, kd=5.0),
            internal_force=InternalForce(min_normal=4.0, period=0.04),
        )
    return ExperimentScenario(
        grasp="package://rolldrake/grasps/disc3.yaml",
        hand="",
        generated_hand=GeneratedHand(joints=3),
        servo=Servo(kp=200.0, kd=5.0),
        internal_force=InternalForce(min_normal=4.0, period=0.04),
    )


@pytest.mark.parametrize("hand", ["sec9", "fig3c", "disc3"])
@pytest.mark.parametrize("feed_forward", [False, True])
def test_eq28_equals_the_dense_pseudo_inverse_of_the_plant_jacobian(sec9, hand, feed_forward):
    """theta_dot = J_F^+ D_LB B e + (I - J_F^+ J_F) z with J_F from the plant's
    CalcJacobianTranslationalVelocity at the contact points, D_LB and B from
    the reference geometry, numpy's pinv; for three hands."""
    sc, es = sec9 if hand == "sec9" else (lambda s: (s, make_experiment_diagram(s)))(_other_hand(hand))
    ref = Reference(es.plant, es.hand, es.grasp, es.zeta)
    rng = np.random.default_rng(1)
    I_M = len(es.zeta)
    k = rng.uniform(10.0, 25.0, I_M)
    for _ in range(5):
        x = _perturbed_state(es, sc, rng)
        g, gr = es.estimator.geometry(x), ref.geometry(x)
        desired = np.r_[g.zeta + rng.uniform(-1e-3, 1e-3, I_M), rng.uniform(-0.01, 0.01, I_M), np.zeros(I_M)]
        theta = x[es.hand.finger_q]
        theta_0 = theta + rng.uniform(-0.1, 0.1, theta.size)
        cmd = eq28(x, es.estimator.consts, g, desired, Eq28Gains(k, feed_forward, 5.0), theta_0)
        J = ref.J_F(x)
        e = k * (desired[:I_M] - gr.zeta) + (desired[I_M : 2 * I_M] if feed_forward else 0.0)
        Jp = np.linalg.pinv(J)
        want = Jp @ gr.D_LB @ gr.B @ e + (np.eye(theta.size) - Jp @ J) @ (-5.0 * (theta - theta_0))
        assert np.allclose(cmd, want, rtol=1e-9, atol=1e-12)
        assert np.allclose(J @ cmd, gr.D_LB @ gr.B @ e, atol=1e-12)  # the contact points move as the objects must


def test_eq28_step_keeps_the_pads_on_the_discs_to_second_order(sec9):
    """Moving the joints by h theta_dot_cmd and the objects by h B zeta_dot
    (C = D_LB B: the contact-point velocities the objects' motion needs) keeps
    each pad tangent to its disc to O(h^2): the gap n . (c - O) - R of every
    finger contact shrinks 100 times when h shrinks 10 times."""
    sc, es = sec9
    x0 = initial_plant_state(es, sc)
    g = es.estimator.geometry(x0)
    zeta_dot = np.array([0.004, -0.003, 0.2, 0.01])
    desired = np.r_[g.zeta, zeta_dot, np.zeros(4)]
    theta = x0[es.hand.finger_q]
    cmd = eq28(x0, es.estimator.consts, g, desired, Eq28Gains(np.zeros(4), True, 0.0), theta)
    pdot = g.B @ zeta_dot
    radii = np.array([es.grasp.objects[fc.object].radius for fc in es.grasp.finger_contacts])

    def gaps(h):
        x = x0.copy()
        x[es.hand.finger_q] += h * cmd
        x[es.hand.object_q] += h * pdot
        gh = es.estimator.geometry(x)
        c = np.array([gh.p_B[3 * fc.object : 3 * fc.object + 2] for fc in es.grasp.finger_contacts])
        normal = np.c_[-gh.pad_dir[:, 1], gh.pad_dir[:, 0]]
        return np.einsum("ij,ij->i", normal, c - gh.pad_origin) - radii

    g1, g2 = np.abs(gaps(1e-3)), np.abs(gaps(1e-4))
    assert np.all(g1 > 1e-12)  # a real second-order residual, not exact cancellation
    assert np.all(g2 < g1 / 50)


def _short(sc, duration=0.4, **eq28):
    sc = copy.deepcopy(sc)
    sc.duration = duration
    for k, v in eq28.items():
        setattr(sc.eq28, k, v)
    return sc


@pytest.fixture(scope="module")
def short_runs(sec9):
    """0.4 s of the default run (y_B2 rising), eq. 28 and feed-forward."""
    sc, _ = sec9
    out = {}
    for ff in (False, True):
        s = _short(sc, feed_forward=ff)
        es = make_experiment_diagram(s)
        out[ff] = (s, es, simulate_experiment(es, s, progress=False))
    return out


def test_eq28_lag_follows_its_first_order_model(short_runs):
    """Under eq. 28 with a fast servo each zeta error obeys e_dot = zeta_d_dot -
    K e: integrated from the logged zeta_d, the model's y_B2 lag agrees with
    the simulated one within 10 % of its peak (0.4 s into the 1 s rise)."""
    sc, _, r = short_runs[False]
    assert r.failure is None
    t, zd = r.log["t"], r.log["zeta_d"][:, 3]
    lag_sim = zd - r.log["zeta"][:, 3]
    e, model = 0.0, [0.0]
    for i in range(len(t) - 1):  # exact for zeta_d_dot linear within a sample
        dt, K = t[i + 1] - t[i], sc.eq28.k
        a = (zd[i + 1] - zd[i]) / dt
        e = e * np.exp(-K * dt) + a / K * (1 - np.exp(-K * dt))
        model.append(e)
    model = np.array(model)
    assert lag_sim.max() > 3e-4  # the lag is there: about zeta_d_dot / K
    assert np.abs(lag_sim - model).max() < 0.1 * model.max()
    assert r.summary["max_lag_during_moves"]["right.y"] == pytest.approx(lag_sim.max())


def test_feed_forward_removes_most_of_the_lag(short_runs):
    lag = {ff: short_runs[ff][2].summary["max_lag_during_moves"]["right.y"] for ff in (False, True)}
    assert short_runs[True][2].failure is None
    assert lag[True] < 0.1 * lag[False]


def test_drake_servo_tracks_the_command_and_self_motion_stays_bounded(short_runs):
    """The plant's PD actuators follow theta_dot_cmd (logged) closely, the
    held components stay within 0.1 mm / 5 mrad, and the redundant fingers'
    self-motion stays within 0.05 rad."""
    for ff in (False, True):
        _, es, r = short_runs[ff]
        log = r.log
        assert log["theta_dot_cmd"].shape == log["q"].shape
        v_f = log["v"][:, es.hand.finger_v]
        peak = np.abs(log["theta_dot_cmd"]).max()
        assert peak > 0.1  # f3 moves
        assert np.abs(v_f - log["theta_dot_cmd"]).max() < 0.2 * peak
        err = np.abs(log["zeta"] - log["zeta_d"]).max(axis=0)
        assert err[0] < 1e-4 and err[1] < 1e-4 and err[2] < 5e-3
        sm = r.summary["max_self_motion"]
        assert set(sm) == {"f1", "f2", "f3"} and max(sm.values()) < 0.05


def run(*args):
    return subprocess.run([sys.executable, "-m", "rolldrake", *args], capture_output=True, text=True, cwd=ROOT)


def _lines(err):
    return [ln for ln in err.strip().splitlines() if not ln.startswith("INFO:drake")]


def test_cli_bad_input_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "models" / "scenarios" / "sec9.yaml").read_text().replace("kp: 1.0", "kp: -1.0"))
    out = run("experiment", "--scenario", str(bad), "--out", str(tmp_path / "o"))
    assert out.returncode == 2 and _lines(out.stderr) == [f"error: {bad}: servo.kp: must be > 0 and <= 1e+07, got -1"]


def test_cli_without_preload_loses_contact_exit_1_logs_kept(tmp_path):
    """Eq. 28 alone has no internal force: started without the preload
    (internal_force.mode: none), the pads carry no squeeze and the run stops."""
    sc = tmp_path / "nopreload.yaml"
    sc.write_text((ROOT / "models" / "scenarios" / "sec9.yaml").read_text().replace("mode: qp", "mode: none"))
    out = run("experiment", "--scenario", str(sc), "--duration", "0.1", "--out", str(tmp_path / "o"))
    assert out.returncode == 1, out.stderr
    assert "FAILED: contact lost" in out.stderr
    log = np.load(tmp_path / "o" / "log.npz")
    assert "theta_dot_cmd" in log and len(log["t"]) > 1
    assert (tmp_path / "o" / "summary.json").is_file() and (tmp_path / "o" / "experiment.png").is_file()


def test_hydroelastic_short_run_keeps_every_contact():
    """0.3 s with hydroelastic contact: no failure, every contact carries force,
    y_B2 lags by about zeta_d_dot / K as with point contact."""
    s = _short(load_experiment(contact_model="hydroelastic"), duration=0.3)
    es = make_experiment_diagram(s)
    r = simulate_experiment(es, s, progress=False)
    assert r.failure is None and r.summary["min_normal_force"] > 0.05
    after = r.log["t"] >= 0.2
    lag = (r.log["zeta_d"] - r.log["zeta"])[after, 3]
    t = r.log["t"][after]
    rate = 0.01 * (30 * t**2 - 60 * t**3 + 30 * t**4)  # the minimum-jerk rise's zeta_d_dot
    assert np.all(np.abs(lag - rate / s.eq28.k) < 0.25 * rate / s.eq28.k)


def test_preload_squeeze_is_what_drake_measures(short_runs):
    """The preload's contact forces (chosen by the QP, turned into joint
    offsets through the servo's stiffness) are the normal forces Drake's
    contact results show once the contacts have taken them up (40-80 ms, the
    rise barely started): within 3 %; and every one >= min_normal."""
    sc, _, r = short_runs[False]
    log = r.log
    chosen = log["internal_force"][0, 0::2]  # (normal, tangential) per finger contact
    assert np.all(chosen >= sc.internal_force.min_normal - 1e-6)
    early = (log["t"] >= 0.04) & (log["t"] <= 0.08)
    measured = log["f_normal"][early, : len(chosen)]
    assert np.all(np.abs(measured - chosen) < 0.03 * chosen)


def test_eq28_drives_a_generated_three_joint_hand():
    """The servo is not Section IX's alone: one disc (1 kg) held by a generated
    hand of three three-joint fingers turns by 0.05 rad in 0.3 s; the phi lag
    follows eq. 28's first-order model and the held components stay put."""
    sc = _other_hand("disc3")
    sc.moves, sc.duration = [Move("disc.phi", 0.05, 0.0, 0.3)], 0.3
    es = make_experiment_diagram(sc)
    r = simulate_experiment(es, sc, progress=False)
    assert r.failure is None and r.summary["min_normal_force"] > 1.0
    t, zd, z = r.log["t"], r.log["zeta_d"][:, 2], r.log["zeta"][:, 2]
    e, model = 0.0, [0.0]
    for i in range(len(t) - 1):
        dt, K = t[i + 1] - t[i], sc.eq28.k
        e = e * np.exp(-K * dt) + (zd[i + 1] - zd[i]) / dt / K * (1 - np.exp(-K * dt))
        model.append(e)
    assert np.abs((zd - z) - np.array(model)).max() < 0.15 * max(model)
    assert np.abs(r.log["zeta"][:, :2] - r.log["zeta_d"][:, :2]).max() < 2e-4
