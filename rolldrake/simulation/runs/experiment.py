"""The Section IX experiment (Fig. 7) for any planar grasp: the fingers'
joints are velocity servos (Drake's PD-controlled actuators) driven by the
eq. 28 command (`velocity_servo.py`). `make_experiment_diagram` is the
tracking run's assembly (`tracking.build_zeta_run`) with the servo in place of eq. 25;
`simulate_experiment` runs it through `tracking.simulate_tracking` and adds the
lag and settling of eq. 28; `write_experiment_outputs` writes log.npz (with
theta_dot_cmd), summary.json, experiment.png and replay.html.
`models/scenarios/sec9.yaml` is the default run."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from rolldrake.inputs.paths import MODELS
from rolldrake.simulation.runs.tracking import (
    RunResult,
    TrackingSystem,
    build_zeta_run,
    simulate_tracking,
    write_outputs,
)
from rolldrake.simulation.scenario import InternalForce, Scenario, ScenarioError, load_scenario
from rolldrake.simulation.systems.velocity_servo import add_velocity_servo, set_servo_gains

DEFAULT_EXPERIMENT = MODELS / "scenarios" / "sec9.yaml"


@dataclass
class Servo:
    """The joint velocity servos: Drake's PD-controlled actuators,
    tau = kp (theta_ref + int theta_dot_cmd - theta) + kd (theta_dot_cmd - theta_dot)."""

    kp: float = 1.0  # N m / rad
    kd: float = 0.02  # N m s / rad


@dataclass
class Eq28:
    """theta_dot = K J_F^+ C (zeta_d - zeta), K = k I, C = D_LB B (eq. 28);
    feed_forward adds J_F^+ C zeta_d_dot; self_motion [1/s] pulls redundant
    fingers back to their starting posture inside the null space of J_F."""

    k: float = 20.0  # 1/s
    feed_forward: bool = False
    self_motion: float = 5.0  # 1/s


@dataclass
class ExperimentScenario(Scenario):
    """A Scenario whose fingers are driven by the eq. 28 velocity servo. Of
    the eq. 25 fields only internal_force is used: min_normal and
    friction_margin choose the starting preload (docs/decisions/experiment-eq28.md)."""

    grasp: str = "package://rolldrake/grasps/sec9.yaml"
    hand: str = "package://rolldrake/hand_sec9.sdf"
    servo: Servo = field(default_factory=Servo)
    eq28: Eq28 = field(default_factory=Eq28)
    control_period: float = 0.008  # the eq. 28 command is sampled (125 Hz) and held
    # its period is unused (the preload is chosen once) but must be a multiple of control_period
    internal_force: InternalForce = field(default_factory=lambda: InternalForce(period=0.04))
    # the run's final errors are judged against these (m, rad)
    tolerance: float = 0.0005
    tolerance_angle: float = 0.005


def load_experiment(path: str | Path | None = None, contact_model: str | None = None) -> ExperimentScenario:
    """An experiment scenario YAML (models/scenarios/sec9.yaml by default)."""
    sc = load_scenario(path if path is not None else DEFAULT_EXPERIMENT, contact_model, schema=ExperimentScenario)
    validate_experiment(sc)
    return sc


def validate_experiment(sc: ExperimentScenario) -> None:
    """The experiment's rule that ties two fields together (each field's type and
    range, servo and eq28 included, are the limits table's: `scenario.validate`)."""
    if not sc.control_period >= sc.plant.time_step:
        raise ScenarioError(
            f"{sc.source}: control_period: the eq. 28 command is sampled: needs >= plant.time_step "
            f"({sc.plant.time_step}), got {sc.control_period}"
        )


@dataclass
class ExperimentSystem(TrackingSystem):
    """The tracking run's handles (`controller` is the eq. 28 VelocityServo)
    and the servo's C++ part (`velocity_servo.make_servo_reference`)."""

    servo_reference: object = None


def make_experiment_diagram(
    sc: ExperimentScenario, meshcat: Meshcat | None = None, force: bool = False, stop=None
) -> ExperimentSystem:
    """Plant with hand (PD-controlled joint actuators) and discs, zeta
    estimator, desired trajectory, eq. 28 velocity command with its servo
    reference, contact monitor, run checks, loggers and (with a Meshcat) the
    visualizer."""
    validate_experiment(sc)

    def eq28(builder, plant, hand, grasp, estimator, desired_port, zeta):
        servo, servo_reference = add_velocity_servo(builder, plant, hand, grasp, estimator, desired_port, sc, zeta)
        ports = {
            "tau": plant.get_net_actuation_output_port(),
            "internal_force": servo.internal_force_output,
            "theta_dot_cmd": servo.theta_dot_cmd_output,
        }
        return servo, ports, {"servo_reference": servo_reference}

    return build_zeta_run(
        sc,
        eq28,
        "rolldrake_experiment",
        meshcat,
        force,
        stop,
        customize=lambda p: set_servo_gains(p, sc.servo.kp, sc.servo.kd),
        system=ExperimentSystem,
    )


def simulate_experiment(es: ExperimentSystem, sc: ExperimentScenario, progress: bool | None = None) -> RunResult:
    """`simulate_tracking` of the experiment diagram, with the lag, settling,
    servo and self-motion figures added to the summary (`experiment_metrics`)."""
    result = simulate_tracking(es, sc, progress)
    result.summary.update(experiment_metrics(es, sc, result.log))
    return result


def experiment_metrics(es: ExperimentSystem, sc: ExperimentScenario, log: dict) -> dict:
    """Lag during the moves (max |zeta - zeta_d| while a move runs, and the
    eq. 28 estimate max |zeta_d_dot| / K), the error when they end, settling after them (time from the
    last move's end until every error stays within tolerance), the servo's
    velocity error, and each redundant finger's self-motion (the largest
    component of theta - theta(0) along the null space of J_j)."""
    t, err = log["t"], log["zeta"] - log["zeta_d"]
    tol = np.array([sc.tolerance_angle if z.endswith(".phi") else sc.tolerance for z in es.zeta])
    moving = np.zeros(len(t), bool)
    for mv in sc.moves:
        moving |= (t >= mv.start) & (t <= mv.end)
    t_moves = max((mv.end for mv in sc.moves), default=0.0)
    zd_dot = np.array([_peak_rate(es.zeta, sc.moves, z) for z in es.zeta])
    settle = None
    if len(t) and t[-1] >= t_moves:
        bad = np.flatnonzero(np.any(np.abs(err) > tol, axis=1) & (t >= t_moves))
        last_bad = t[bad[-1]] if bad.size else None
        if last_bad is None:
            settle = 0.0
        elif bad[-1] + 1 < len(t):
            settle = float(t[bad[-1] + 1] - t_moves)
    within = bool(len(t)) and bool(np.all(np.abs(err[-1]) <= tol))
    v_f = log["v"][:, es.hand.finger_v] if len(t) else np.zeros((0, es.hand.finger_v.size))
    servo_err = np.abs(v_f - log["theta_dot_cmd"]) if len(t) else np.zeros((0, 1))
    return {
        "controller": "eq. 28 velocity servo" + (" with feed-forward" if sc.eq28.feed_forward else ""),
        "eq28": {"k": sc.eq28.k, "feed_forward": sc.eq28.feed_forward, "self_motion": sc.eq28.self_motion},
        "servo": {"kp": sc.servo.kp, "kd": sc.servo.kd},
        "max_lag_during_moves": {
            z: float(np.abs(err[moving, i]).max()) if moving.any() else None for i, z in enumerate(es.zeta)
        },
        "expected_lag": {
            z: (0.0 if sc.eq28.feed_forward else float(zd_dot[i] / sc.eq28.k) if sc.eq28.k > 0 else None)
            for i, z in enumerate(es.zeta)
        },
        "error_at_moves_end": {
            z: float(err[np.argmin(np.abs(t - t_moves)), i]) if len(t) and t[-1] >= t_moves else None
            for i, z in enumerate(es.zeta)
        },
        "settling_time_after_moves": settle,
        "tolerance": {z: float(x) for z, x in zip(es.zeta, tol)},
        "final_within_tolerance": within,
        "max_servo_velocity_error": float(servo_err.max()) if servo_err.size else None,
        "max_self_motion": self_motion_extent(es, log),
    }


def _peak_rate(zeta, moves, name) -> float:
    """max |zeta_d_dot| of the minimum-jerk moves of `name` (1.875 delta / T each, summed if they overlap)."""
    return float(sum(1.875 * abs(mv.delta) / (mv.end - mv.start) for mv in moves if mv.zeta == name))


def self_motion_extent(es: ExperimentSystem, log: dict) -> dict:
    """Per finger with more than two joints: the largest excursion [rad] of its
    self-motion, the accumulated joint motion along the unit null vector n_j
    of J_j, sum_i n_j(t_i) . (theta_j(t_i+1) - theta_j(t_i)) (n_j's sign kept
    continuous): the motion eq. 28's J_F^+ leaves to the null-space term."""
    out = {}
    n_t = len(log["t"])
    if not n_t:
        return out
    x = np.zeros((n_t, es.plant.num_multibody_states()))
    x[:, es.hand.finger_q] = log["q"]
    x[:, es.hand.object_q] = log["p_B"].reshape(n_t, -1)
    geoms = [es.estimator.geometry(xi) for xi in x]
    theta = log["q"]
    for j, f in enumerate(es.hand.fingers):
        if f.s <= 2:
            continue
        k0, k1 = es.hand.start[j], es.hand.start[j + 1]
        acc, worst, prev = 0.0, 0.0, None
        for i in range(n_t - 1):
            P, o = geoms[i].contact_W[j], geoms[i].o[k0:k1]
            J = np.array([[-(P[1] - ok[1]) for ok in o], [P[0] - ok[0] for ok in o]])
            n = np.linalg.svd(J)[2][-1]
            if prev is not None and n @ prev < 0:
                n = -n
            prev = n
            acc += float(n @ (theta[i + 1, k0:k1] - theta[i, k0:k1]))
            worst = max(worst, abs(acc))
        out[f.name] = worst
    return out


def write_experiment_outputs(
    es: ExperimentSystem, sc: ExperimentScenario, result: RunResult, out_dir, meshcat: Meshcat | None = None, stop=None
) -> list[str]:
    """log.npz (with theta_dot_cmd), summary.json, experiment.png and (with a
    Meshcat) replay.html, as `tracking.write_outputs` writes them; returns the names written."""
    ff = ", feed-forward" if sc.eq28.feed_forward else ""
    head = f"Section IX experiment, eq. 28 velocity servo (K = {sc.eq28.k:g}/s{ff}; Fig. 7 layout)"
    return write_outputs(es, sc, result, out_dir, meshcat, stop=stop, plot_name="experiment.png", plot_head=head)
