"""zeta sensed from the joints (systems/joint_estimator.py, numerics/rolling.py):
fed the joint angles of an exact rolling motion, the estimate follows the
objects to its integration error, and an estimator with a wrong sign does
not; it cannot read an object's state; a Fig. 6 run sensed from the joints
tracks, with its drift logged."""

from __future__ import annotations

import numpy as np
import pytest

from rolldrake.analysis.motion import selection_matrix
from rolldrake.simulation.numerics.rolling import contact_gaps, rolling_step
from rolldrake.simulation.runs.tracking import initial_plant_state, make_tracking_diagram, simulate_tracking
from rolldrake.simulation.scenario import load_scenario
from rolldrake.simulation.systems.joint_estimator import JointZetaEstimator, encoder_matrix

T_MOVE = 0.5  # s
#: the exact motion: zeta(t) = zeta(0) + A s(t / T_MOVE), s the minimum-jerk profile
A = np.array([0.004, -0.003, 0.05, 0.01])  # left.x, left.y [m], left.phi [rad], right.y [m]


def _s(t):
    x = np.clip(t / T_MOVE, 0.0, 1.0)
    return 10 * x**3 - 15 * x**4 + 6 * x**5, (30 * x**2 - 60 * x**3 + 30 * x**4) / T_MOVE


@pytest.fixture(scope="module")
def fig6():
    sc = load_scenario()
    sc.sensing = "joints"
    ts = make_tracking_diagram(sc)
    return sc, ts, initial_plant_state(ts, sc)


def _reference_rates(ts, theta, p, zeta_dot):
    """The rolling motion written the other way round from the estimator's,
    from the hand's own chain (`PlanarFinger.chain`) and numpy:
    p_B_dot = B zeta_dot (B from [D_O; E_B] B = [0; I]), then per finger the
    joint rates that move its material point at the contact with the disc's,
    theta_dot_j = J_j^+ (c_dot + omega z x (P - c))."""
    grasp, hand = ts.grasp, ts.hand
    E_B = selection_matrix(grasp, ts.zeta)
    D_O = np.zeros((2 * grasp.r, 3 * grasp.m))
    for t, oc in enumerate(grasp.object_contacts):
        i, l = oc.i, oc.l
        d = p[3 * i : 3 * i + 2] - p[3 * l : 3 * l + 2]
        n = d / np.linalg.norm(d)
        for b, r, sign in ((i, -grasp.objects[i].radius * n, 1.0), (l, grasp.objects[l].radius * n, -1.0)):
            D_O[2 * t : 2 * t + 2, 3 * b : 3 * b + 3] = sign * np.array([[1, 0, -r[1]], [0, 1, r[0]]])
    B = np.linalg.solve(np.vstack([D_O, E_B]), np.vstack([np.zeros((2 * grasp.r, len(ts.zeta))), np.eye(4)]))
    p_dot = B @ zeta_dot
    theta_dot = np.empty_like(theta)
    for j, (f, fc) in enumerate(zip(hand.fingers, grasp.finger_contacts)):
        k0, k1 = hand.start[j], hand.start[j + 1]
        o, T = f.chain(theta[k0:k1])
        i = fc.object
        c = p[3 * i : 3 * i + 2]
        P = c - grasp.objects[i].radius * np.array([-np.sin(T[2]), np.cos(T[2])])
        w = p_dot[3 * i + 2]
        v = p_dot[3 * i : 3 * i + 2] + w * np.array([-(P - c)[1], (P - c)[0]])
        J = np.array([[-(P - ok)[1] for ok in o], [(P - ok)[0] for ok in o]])
        theta_dot[k0:k1] = np.linalg.pinv(J) @ v
    return theta_dot, p_dot


@pytest.fixture(scope="module")
def rolling_motion(fig6):
    """(t, theta(t), p_B(t)) of the exact rolling motion on a 0.25 ms grid,
    integrated by RK4 (its error ~ (h omega)^4 per unit time: far below 1e-12 m)."""
    _, ts, x0 = fig6
    h, n_steps = 2.5e-4, int(round(T_MOVE / 2.5e-4))
    nF = ts.hand.finger_q.size
    y = np.r_[x0[ts.hand.finger_q], x0[ts.hand.object_q]]

    def f(t, y):
        td, pd = _reference_rates(ts, y[:nF], y[nF:], A * _s(t)[1])
        return np.r_[td, pd]

    ys = [y]
    for k in range(n_steps):
        t = k * h
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ys.append(y)
    ys = np.array(ys)
    return np.arange(n_steps + 1) * h, ys[:, :nF], ys[:, nF:]


def _state(ts, x0, theta, p):
    x = x0.copy()
    x[ts.hand.finger_q], x[ts.hand.object_q] = theta, p
    return x


def test_the_reference_motion_is_pure_rolling(fig6, rolling_motion):
    """Independent of the estimator: along the reference every pad stays
    tangent and the discs touch (`contact_gaps` < 1e-12 m), and each contact
    point travels as far along its pad as around its disc (Montana's disc on
    a line, docs/decisions/montana-forms.md: u_F' = R w, equal arc lengths)."""
    _, ts, x0 = fig6
    t, theta, p = rolling_motion
    est = ts.sensor
    for k in range(0, len(t), 100):
        gaps, _ = contact_gaps(_state(ts, x0, theta[k], p[k]), est._consts_t)
        assert np.abs(gaps).max() < 1e-12  # RK4's error and round-off, far below it
    g0, g1 = est.geometry(_state(ts, x0, theta[0], p[0])), est.geometry(_state(ts, x0, theta[-1], p[-1]))
    for j, fc in enumerate(ts.grasp.finger_contacts):
        i, R = fc.object, ts.grasp.objects[fc.object].radius
        # the contact point's angle on the disc, in the disc's own frame
        alpha = [np.arctan2(g.u[j, 1], g.u[j, 0]) - g.p_B[3 * i + 2] for g in (g0, g1)]
        along_pad = g1.pad_s[j] - g0.pad_s[j]
        assert abs(along_pad) > 1e-4  # the motion does roll every contact (0.1 mm at least)
        assert abs(abs(along_pad) - R * abs(alpha[1] - alpha[0])) < 1e-9  # RK4 error over the travel


def _estimate(ts, x0, theta, every: int, est=None):
    """The estimator's p_B_hat fed the joint angles theta[::every] (one update per sample)."""
    est = est or ts.sensor
    p = x0[ts.hand.object_q].copy()
    out = [p]
    for k in range(every, len(theta), every):
        p = est.step(p, theta[k - every], theta[k])
        out.append(p)
    return np.array(out)


def test_estimate_follows_a_rolling_motion_to_its_integration_error(fig6, rolling_motion):
    """The midpoint rule is second order in the joint increment d: its local
    error is about R |d|^3 (the pose's third derivative in theta scales with
    the disc radius R per rad^3), so over N steps of 1 ms the error stays below
    N R max|d|^3 (measured: 36 times below it), and halving the step divides it
    by 4 (between 3.5 and 4.5; measured 4.00). With the projection onto the
    contacts (the scenario's default) it stays below the bound too."""
    sc, ts, x0 = fig6
    t, theta, p = rolling_motion
    plain = JointZetaEstimator(
        ts.plant, ts.hand, ts.grasp, ts.zeta, x0[ts.hand.object_q], x0[ts.hand.finger_q], 1e-3, 0
    )
    errs = {}
    for every in (8, 4):  # 2 ms, 1 ms on the 0.25 ms grid
        ph = _estimate(ts, x0, theta, every, plain)
        errs[every] = np.abs(ph - p[::every]).max()
    d = np.abs(np.diff(theta[::4], axis=0)).max()
    R = max(o.radius for o in ts.grasp.objects)
    bound = (len(theta[::4]) - 1) * R * d**3
    assert errs[4] < bound, (errs, bound)
    assert 3.5 < errs[8] / errs[4] < 4.5, errs
    assert sc.joint_projection
    projected = _estimate(ts, x0, theta, 4)  # ts.sensor: the scenario's default, projected
    assert np.abs(projected - p[::4]).max() < bound


def test_an_estimator_with_a_wrong_sign_does_not_follow(fig6, rolling_motion):
    """The same integration with the contact lever arms R u of the wrong sign
    (the disc's contact point taken on its far side) ends more than 0.1 mm off:
    the tolerance above tells a right estimator from a wrong one by 4 orders."""
    _, ts, x0 = fig6
    t, theta, p = rolling_motion
    c = ts.sensor.consts._replace(R=-ts.sensor.consts.R)
    wrong = tuple(c)
    ph = x0[ts.hand.object_q].copy()
    for k in range(4, len(theta), 4):
        ph = rolling_step(_state(ts, x0, theta[k - 4], ph), wrong, ts.sensor._zeta_idx, theta[k], 0)
    assert np.abs(ph - p[-1]).max() > 1e-4


def test_the_estimator_cannot_read_the_objects(fig6):
    """Structural: the estimator's only input is [theta, theta_dot] of the finger
    joints, fed by the joint encoders' selection matrix, whose columns of every
    object coordinate (positions and velocities) are zero; the controller reads
    the estimator's state, not the plant's."""
    _, ts, _ = fig6
    est, plant, hand = ts.sensor, ts.plant, ts.hand
    assert isinstance(est, JointZetaEstimator) and est is not ts.estimator
    assert est.num_input_ports() == 1
    nF = hand.finger_q.size
    assert est.joint_input.size() == 2 * nF
    cmap = ts.diagram.connection_map()
    src_sys, src_port = cmap[(est, est.joint_input.get_index())]
    assert src_sys.get_name() == "joint encoders"
    S = src_sys.D()
    nq = plant.num_positions()
    assert np.all(S[:, hand.object_q] == 0) and np.all(S[:, nq + hand.object_v] == 0)  # exact: a selection
    assert np.array_equal(S, encoder_matrix(plant, hand))
    ctrl = ts.controller
    assert cmap[(ctrl, ctrl.state_input.get_index())] == (est, est.estimated_state_output.get_index())
    assert cmap[(ctrl, ctrl.geometry_input.get_index())] == (est, est.geometry_output.get_index())
    # the judge (monitor, run checks) still reads the truth
    assert cmap[(ts.monitor, ts.monitor.geometry_input.get_index())][0] is ts.estimator


def test_fig6_run_sensed_from_the_joints_tracks_and_logs_its_drift(fig6):
    """The Fig. 6 run (1 s, from its initial error of 4 mm and 0.04 rad) with
    zeta from the joints: no run check fails; true-state sensing ends at least
    1000 times closer than it starts, joint sensing at least 10 times (measured
    19-93 times: the truth is off by the estimate's drift, which the
    controller cannot see) and the error it sees at least 30 times (measured
    68-300); the log's three zetas agree (zeta - zeta_d = (zeta_hat - zeta_d) -
    (zeta_hat - zeta)); the drift is logged and below 3 mm and 20 mrad
    (measured at most 1.5 mm and 10.2 mrad, in the first plant steps: the
    squeeze presses the pads 2.5 mm into the discs)."""
    sc, ts, _ = fig6
    err0 = np.array([sc.initial_error[z] for z in ts.zeta])
    state_sc = load_scenario()
    state = simulate_tracking(make_tracking_diagram(state_sc), state_sc, progress=False)
    assert state.failure is None, state.failure
    assert np.all(np.abs(np.array(list(state.summary["final_error"].values()))) < np.abs(err0) / 1000)
    result = simulate_tracking(ts, sc, progress=False)
    s, log = result.summary, result.log
    assert result.failure is None, result.failure
    err = log["zeta"][-1] - log["zeta_d"][-1]
    sensed = np.array(list(s["final_error_sensed"].values()))
    assert np.all(np.abs(err) < np.abs(err0) / 10), err
    assert np.all(np.abs(sensed) < np.abs(err0) / 30), sensed
    assert np.allclose(err, sensed - (log["zeta_est"][-1] - log["zeta"][-1]), atol=1e-12)  # round-off
    assert s["sensing"] == "joints (projected)"
    assert log["drift"].shape == (len(log["t"]), 2) and log["zeta_est"].shape == log["zeta"].shape
    assert s["drift_max"]["left"] == log["drift"][:, 0].max()  # exact: the summary is the log's maximum
    assert 0 < max(s["drift_max"].values()) < 3e-3 and max(s["drift_angle_max"].values()) < 0.02
    # under true-state sensing the estimate is the truth
    assert np.all(state.log["drift"] == 0) and np.array_equal(state.log["zeta_est"], state.log["zeta"])  # exact: same


def _fixed_camera_diagram(ts, x_true, p_hat0, cam):
    """A JointZetaEstimator corrected by a Camera, both fed constant inputs:
    the joints at rest, the objects where x_true has them."""
    from pydrake.systems.framework import DiagramBuilder

    from rolldrake.simulation.systems.camera import Camera

    b = DiagramBuilder()
    est = b.AddSystem(
        JointZetaEstimator(ts.plant, ts.hand, ts.grasp, ts.zeta, p_hat0, x_true[ts.hand.finger_q], 0.001, 0, camera=cam)
    )
    camera = b.AddSystem(
        Camera(ts.plant, ts.hand, cam.rate, cam.noise_position, cam.noise_angle, cam.latency, cam.seed, 1.0)
    )
    b.Connect(camera.frame_output, est.camera_input)
    b.ExportInput(camera.state_input, "x")
    b.ExportInput(est.joint_input, "joints")
    d = b.Build()
    return d, est, camera


def _held_still(d, ts, x0, t):
    """Simulate diagram d with the plant state fixed at x0 and the joints at rest until t; its context."""
    from pydrake.systems.analysis import Simulator

    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    d.get_input_port(0).FixValue(ctx, x0)
    d.get_input_port(1).FixValue(ctx, np.r_[x0[ts.hand.finger_q], np.zeros(ts.hand.finger_q.size)])
    sim.AdvanceTo(t)
    return ctx


def test_camera_frames_arrive_late_with_seeded_noise_and_correct_the_estimate(fig6):
    """A camera at 20 Hz, 20 ms late: by t = 0.2505 s the newest frame delivered
    is the one taken at 0.2 s (the one of 0.25 s arrives at 0.27 s), its poses
    the truth plus frame 4's draw of default_rng(seed) times the standard
    deviations. With the joints at rest and the estimate 1 mm and 10 mrad off,
    each of the five frames delivered by then (taken at 0, 0.05, ..., 0.2 s)
    moves it by gain times its error: (1 - gain)^5 of the offset is left."""

    from rolldrake.simulation.scenario import CameraSpec

    _, ts, x0 = fig6
    nB = ts.hand.object_q.size
    offset = np.tile([1e-3, -1e-3, 0.01], nB // 3)
    p_true = x0[ts.hand.object_q]
    noiseless = CameraSpec(rate=20.0, noise_position=0.0, noise_angle=0.0, latency=0.02, seed=3, gain=0.4)
    d, est, _ = _fixed_camera_diagram(ts, x0, p_true + offset, noiseless)
    ctx = _held_still(d, ts, x0, 0.2505)
    p_hat = est.p_hat_output.Eval(est.GetMyContextFromRoot(ctx))
    assert np.allclose(p_hat - p_true, 0.6**5 * offset, rtol=1e-9, atol=1e-15)  # round-off of five corrections

    noisy = CameraSpec(rate=20.0, noise_position=2e-4, noise_angle=2e-3, latency=0.02, seed=3, gain=0.4)
    d, est, camera = _fixed_camera_diagram(ts, x0, p_true, noisy)
    ctx = _held_still(d, ts, x0, 0.2505)
    frame = camera.frame_output.Eval(camera.GetMyContextFromRoot(ctx))
    draws = np.random.default_rng(3).normal(size=(int(np.ceil(1.0 * 20)) + 2, nB))
    assert frame[0] == pytest.approx(0.2, abs=1e-9)  # the capture time, on the plant's time grid
    assert np.allclose(frame[1:], p_true + draws[4] * np.tile([2e-4, 2e-4, 2e-3], nB // 3), atol=1e-15)
