"""The tracking run of Section VIII-B (Fig. 6): `make_tracking_diagram`
wires plant, scene graph, zeta estimator, eq. 25 controller, desired
trajectory, loggers and Meshcat; `simulate_tracking` runs it and writes
log.npz, summary.json, tracking.png and replay.html."""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from .analysis import analyze
from .controller import RollingController
from .estimator import ZetaEstimator
from .grasp import Grasp, load_grasp
from .hand import HandModel, add_hand_and_objects, describe_hand, initial_state, resolve
from .monitor import ContactMonitor
from .scenario import Scenario, ScenarioError


@dataclass
class TrackingSystem:
    """The diagram and handles to its parts (ports are kept on the systems)."""

    diagram: object
    plant: object
    scene_graph: object
    hand: HandModel
    grasp: Grasp
    zeta: tuple[str, ...]
    zeta_nominal: np.ndarray
    estimator: ZetaEstimator
    controller: RollingController
    monitor: ContactMonitor
    loggers: dict
    visualizer: object | None


def desired_trajectory(zeta0: np.ndarray, sc: Scenario) -> PiecewisePolynomial:
    """zeta_d(t): all components held, the last (y_B2) rising by `rise` over
    `rise_time` along a minimum-jerk profile 10s^3 - 15s^4 + 6s^5."""
    T = sc.rise_time
    t = np.linspace(0.0, T, 101)
    s = t / T
    z = np.tile(zeta0[:, None], (1, t.size))
    z[-1] += sc.rise * (10 * s**3 - 15 * s**4 + 6 * s**5)
    zero = np.zeros((zeta0.size, 1))
    traj = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t, z, zero, zero)
    if sc.duration > T:
        traj.ConcatenateInTime(PiecewisePolynomial.ZeroOrderHold([T, max(sc.duration, T + 1e-3) + 1.0], z[:, [-1, -1]]))
    return traj


def make_tracking_diagram(sc: Scenario, meshcat: Meshcat | None = None) -> TrackingSystem:
    source = getattr(sc, "source", "<scenario>")
    grasp = load_grasp(resolve(sc.grasp))
    report = analyze(grasp)
    _check_grasp(source, grasp, report)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(sc.plant, builder)
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(sc.gravity, float))
    try:
        add_hand_and_objects(plant, sc.hand, sc.object_model, grasp)
    except RuntimeError as e:
        raise ScenarioError(f"{source}: hand/object_model: {' '.join(str(e).split())}") from None
    missing = [fc.finger for fc in grasp.finger_contacts if not plant.HasModelInstanceNamed(f"hand::{fc.finger}")]
    if missing:
        raise ScenarioError(f"{source}: hand: no finger named {', '.join(missing)} in {sc.hand}")
    plant.Finalize()
    hand = describe_hand(plant, grasp)
    zeta = report.motion.zeta
    zeta_nominal = report.motion.E_B @ np.concatenate(
        [np.r_[o.position, 0.0] for o in grasp.objects]
    )

    estimator = builder.AddNamedSystem("zeta_estimator", ZetaEstimator(plant, hand, grasp, zeta))
    controller = builder.AddNamedSystem(
        "eq25_controller", RollingController(plant, hand, grasp, sc.kp, sc.kv, sc.internal_force, sc.control_period)
    )
    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(plant, scene_graph, hand, grasp))
    source = builder.AddNamedSystem(
        "zeta_desired", TrajectorySource(desired_trajectory(zeta_nominal, sc), output_derivative_order=2)
    )
    builder.Connect(plant.get_state_output_port(), estimator.state_input)
    builder.Connect(plant.get_state_output_port(), controller.state_input)
    builder.Connect(estimator.geometry_output, controller.geometry_input)
    builder.Connect(source.get_output_port(), controller.desired_input)
    builder.Connect(controller.tau_output, plant.get_actuation_input_port())
    builder.Connect(plant.get_contact_results_output_port(), monitor.contact_results_input)
    builder.Connect(estimator.geometry_output, monitor.geometry_input)

    dt = sc.log_period
    loggers = {
        "zeta_desired": LogVectorOutput(source.get_output_port(), builder, dt),
        "state": LogVectorOutput(plant.get_state_output_port(), builder, dt),
        "tau": LogVectorOutput(controller.tau_output, builder, dt),
        "contacts": LogVectorOutput(monitor.contacts_output, builder, dt),
        "internal_force": LogVectorOutput(controller.internal_force_output, builder, dt),
    }
    for name, lg in loggers.items():
        lg.set_name(f"log_{name}")
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration, publish_period=1 / 30)
        )
    diagram = builder.Build()
    diagram.set_name("rolldrake_tracking")
    return TrackingSystem(
        diagram, plant, scene_graph, hand, grasp, zeta, zeta_nominal, estimator, controller, monitor, loggers, visualizer
    )


def _check_grasp(source: str, grasp: Grasp, report) -> None:
    """The tracking run is the Section VIII-B one: two discs, zeta = (x_B1,
    y_B1, phi_B1, y_B2), Conditions 2 and 3 satisfied."""
    o = [ob.name for ob in grasp.objects]
    want = (f"{o[0]}.x", f"{o[0]}.y", f"{o[0]}.phi", f"{o[1]}.y") if len(o) == 2 else None
    if grasp.dimension != 2 or len(o) != 2 or report.motion.zeta != want:
        raise ScenarioError(
            f"{source}: grasp: the tracking run needs a planar grasp of two discs with "
            f"zeta = (x_B1, y_B1, phi_B1, y_B2); {grasp.source} has {len(o)} objects, zeta {list(report.motion.zeta)}"
        )
    if not report.condition_3:
        raise ScenarioError(f"{source}: grasp: {grasp.source} does not satisfy Condition 3 (rolldrake analyze says why)")


def initial_object_poses(ts: TrackingSystem, sc: Scenario) -> dict:
    """Disc poses at zeta_d(0) + initial_error: zeta sets disc 1 (x, y, phi)
    and y_B2; disc 2 keeps touching disc 1 on its nominal side."""
    g = ts.grasp
    z = ts.zeta_nominal + np.asarray(sc.initial_error)
    o1, o2 = g.objects
    side = np.sign(o2.position[0] - o1.position[0]) or 1.0
    d = o1.radius + o2.radius
    dy = z[3] - z[1]
    x2 = z[0] + side * math.sqrt(d * d - dy * dy)
    return {o1.name: (z[0], z[1], z[2]), o2.name: (x2, z[3], 0.0)}


def initial_plant_state(ts: TrackingSystem, sc: Scenario) -> np.ndarray:
    """The run's starting state: discs at zeta_d(0) + initial_error, pads
    placed by inverse kinematics."""
    try:
        return initial_state(ts.plant, ts.hand, ts.grasp, initial_object_poses(ts, sc))
    except ValueError as e:
        raise ScenarioError(f"{getattr(sc, 'source', '<scenario>')}: initial_error: {e}") from None


def make_simulator(ts: TrackingSystem, sc: Scenario) -> Simulator:
    """A Simulator of the tracking diagram at the run's starting state, initialized."""
    simulator = Simulator(ts.diagram)
    ctx = ts.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    ts.plant.SetPositionsAndVelocities(ctx, initial_plant_state(ts, sc))
    simulator.Initialize()
    return simulator


def show_plane_xy(meshcat: Meshcat) -> None:
    """The run lives in the world x-y plane (gravity -y); Meshcat's 2-D mode
    looks at its x-z plane, so the drake tree is shown turned by +90 deg about x."""
    meshcat.SetTransform("/drake", RigidTransform(RollPitchYaw(np.pi / 2, 0.0, 0.0), np.zeros(3)))
    meshcat.Set2dRenderMode(xmin=-0.4, xmax=0.4, ymin=-0.3, ymax=0.3)


def _progress(frac: float, t: float, wall: float) -> None:
    bar = "#" * int(30 * frac)
    sys.stderr.write(f"\r[{bar:<30}] t = {t:5.3f} s  wall {wall:5.1f} s")
    sys.stderr.flush()


@dataclass
class RunResult:
    summary: dict
    failure: str | None


def simulate_tracking(sc: Scenario, out_dir: Path, meshcat: Meshcat | None = None, progress=None) -> RunResult:
    """Run the tracking simulation and write its outputs into out_dir.

    A progress bar goes to stderr when it is a terminal (or progress=True).
    Stops early, keeping the logs written so far, when a contact is lost,
    slips faster than slip_threshold, or the zeta error diverges."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if progress is None:
        progress = sys.stderr.isatty()
    if meshcat is None:
        meshcat = Meshcat()
    ts = make_tracking_diagram(sc, meshcat)
    show_plane_xy(meshcat)
    ts.visualizer.StartRecording()
    simulator = make_simulator(ts, sc)
    root = simulator.get_mutable_context()
    failure, t_fail = None, None
    chunk = 0.01
    steps = max(1, int(round(sc.duration / chunk)))
    wall0 = time.perf_counter()
    checked = 0
    for k in range(1, steps + 1):
        try:
            simulator.AdvanceTo(min(sc.duration, k * chunk))
        except RuntimeError as e:  # e.g. NaN torques once the state has blown up
            failure, t_fail = f"diverged at t = {root.get_time():.3f} s: {' '.join(str(e).split())}", root.get_time()
            break
        failure, checked = _check(ts, root, sc, checked)
        if progress:
            _progress(k / steps, root.get_time(), time.perf_counter() - wall0)
        if failure:
            t_fail = root.get_time()
            break
    wall = time.perf_counter() - wall0
    if progress:
        sys.stderr.write("\n")
    ts.visualizer.StopRecording()
    ts.visualizer.PublishRecording()
    log = collect_log(ts, root)
    summary = summarize(ts, sc, log, wall, failure, t_fail)
    np.savez(out_dir / "log.npz", **log)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out_dir / "replay.html").write_text(meshcat.StaticHtml())
    from .plots import plot_tracking

    plot_tracking(log, ts.zeta, out_dir / "tracking.png", title=f"{sc.plant.contact_model} contact")
    return RunResult(summary, failure)


def _check(ts: TrackingSystem, root, sc: Scenario, checked: int):
    """Look at the samples logged since the last check."""
    contacts = ts.loggers["contacts"].FindLog(root).data()
    zeta = ts.estimator.zeta_of(ts.loggers["state"].FindLog(root).data())
    zd = ts.loggers["zeta_desired"].FindLog(root).data()[: zeta.shape[0]]
    times = ts.loggers["contacts"].FindLog(root).sample_times()
    k = len(ts.monitor.names)
    for c in range(checked, contacts.shape[1]):
        fn, slip = contacts[:k, c], contacts[k:, c]
        t = times[c]
        if t < sc.settle_time:
            continue
        lost = [ts.monitor.names[i] for i in range(k) if fn[i] <= 0.0]
        if lost:
            return f"contact lost at t = {t:.3f} s: {', '.join(lost)}", c + 1
        fast = [i for i in range(k) if np.nan_to_num(slip[i]) > sc.slip_threshold]
        if fast:
            i = fast[0]
            return f"slip at t = {t:.3f} s: {ts.monitor.names[i]} slides at {slip[i]:.4f} m/s (> {sc.slip_threshold} m/s)", c + 1
    if zeta.shape[1]:
        err = np.abs(zeta[:, -1] - zd[:, -1])
        if not np.all(np.isfinite(err)) or err.max() > sc.divergence_error:
            return f"diverged at t = {root.get_time():.3f} s: |zeta - zeta_d| = {np.nanmax(err):.3g}", contacts.shape[1]
    return None, contacts.shape[1]


def collect_log(ts: TrackingSystem, root) -> dict:
    """Arrays on the logger's sample times: t, zeta, zeta_d, p_B, q, tau, f_normal, slip_speed."""
    L = {k: lg.FindLog(root) for k, lg in ts.loggers.items()}
    t = L["state"].sample_times()
    n_t = len(t)
    I_M = len(ts.zeta)
    state = L["state"].data()[:, :n_t]
    nq = ts.plant.num_positions()
    q, v = state[:nq], state[nq:]
    p_B = np.stack([q[d.q : d.q + 3] for d in ts.hand.objects], axis=1)  # (3, m, T)
    fv = np.array([i for f in ts.hand.fingers for i in f.joint_q])
    k = len(ts.monitor.names)
    contacts = L["contacts"].data()[:, :n_t]
    return {
        "t": t,
        "zeta": ts.estimator.zeta_of(state).T,
        "zeta_d": L["zeta_desired"].data()[:I_M, :n_t].T,
        "p_B": np.transpose(p_B, (2, 1, 0)),  # (T, m, 3): x, y, phi per object
        "q": q[fv].T,
        "v": v.T,
        "tau": L["tau"].data()[:, :n_t].T,
        "f_normal": contacts[:k].T,
        "slip_speed": contacts[k:].T,
        "internal_force": L["internal_force"].data()[:, :n_t].T,
        "zeta_names": np.array(ts.zeta),
        "contact_names": np.array(ts.monitor.names),
    }


def summarize(ts, sc, log, wall, failure, t_fail) -> dict:
    err = (log["zeta"][-1] - log["zeta_d"][-1]) if len(log["t"]) else np.full(len(ts.zeta), np.nan)
    t_end = float(log["t"][-1]) if len(log["t"]) else 0.0
    after = log["t"] >= sc.settle_time
    fn = log["f_normal"][after] if after.any() else log["f_normal"]
    slip = np.nan_to_num(log["slip_speed"][after] if after.any() else log["slip_speed"])
    return {
        "contact_model": sc.plant.contact_model,
        "time_step": sc.plant.time_step,
        "t_end": t_end,
        "zeta": list(ts.zeta),
        "final_error": {name: float(e) for name, e in zip(ts.zeta, err)},
        "max_abs_error_after_0.5s": {
            name: float(np.max(np.abs(log["zeta"][log["t"] >= 0.5, i] - log["zeta_d"][log["t"] >= 0.5, i])))
            if np.any(log["t"] >= 0.5)
            else None
            for i, name in enumerate(ts.zeta)
        },
        "max_slip_speed": float(slip.max()) if slip.size else None,
        "max_slip_speed_per_contact": dict(zip(ts.monitor.names, map(float, slip.max(axis=0)))) if slip.size else {},
        "min_normal_force": float(fn.min()) if fn.size else None,
        "min_normal_force_per_contact": dict(zip(ts.monitor.names, map(float, fn.min(axis=0)))) if fn.size else {},
        "contact_lost": bool(failure and failure.startswith("contact lost")),
        "failure": failure,
        "internal_force_qp_failures": ts.controller.qp_failures,
        "wall_time": wall,
        "realtime_factor": t_end / wall if wall > 0 else None,
    }
