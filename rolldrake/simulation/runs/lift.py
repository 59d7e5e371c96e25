"""Section X, Fig. 8: two cylinders lifted from a table by constant finger
torques. `make_lift_diagram` builds the plant (the shared `base.add_plant`;
discs from the grasp with `objects.add_discs`, the table and the two fingers
of `lift_hand`), a `ConstantVectorSource` into the actuation (no feedback
after t = 0), the lift's contact monitor and divergence check
(`systems.monitor`, `systems.checks`), loggers and optionally Meshcat;
`simulate_lift` runs it (the shared loop of `base`) and `write_lift_outputs`
writes log.npz, summary.json, lift.png and replay.html
(`output.write_run_outputs`). The scenario is `lift_scenario`'s, the
summary `lift_summary`'s."""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from rolldrake.analysis.grasp import Grasp
from rolldrake.simulation.plant.hand import describe_finger
from rolldrake.simulation.plant.lift_hand import add_lift_finger, add_table, push_torques
from rolldrake.simulation.plant.objects import add_discs
from rolldrake.simulation.runs import output
from rolldrake.simulation.runs.base import RunResult, add_plant, logged_samples, simulate
from rolldrake.simulation.runs.builders import add_loggers, add_meshcat
from rolldrake.simulation.runs.lift_scenario import (
    DEFAULT_LIFT,
    LiftScenario,
    check_lift,
    contact_angle,
    lift_grasp,
    lift_start,
    load_lift_scenario,
)
from rolldrake.simulation.runs.lift_summary import eq6_check, finger_contact_velocities, lift_verdict, summarize_lift
from rolldrake.simulation.systems.checks import DivergenceCheck
from rolldrake.simulation.systems.monitor import LiftContactMonitor

OUTPUT_FILES = ("log.npz", "summary.json", "lift.png", "replay.html")
LiftResult = RunResult


@dataclass
class LiftSystem:
    """The lift diagram and handles to its parts."""

    diagram: object
    plant: object
    scene_graph: object
    grasp: Grasp
    alpha_deg: float
    poses: list  # FingerPose per finger at the start
    base_angles: np.ndarray
    fingers: list  # PlanarFinger per finger (hand.describe_finger)
    links: list  # per finger: the link bodies
    discs: list  # (body, planar joint) per object
    tau: np.ndarray  # actuation, actuator order
    table_top: float
    monitor: LiftContactMonitor
    checks: DivergenceCheck
    loggers: dict
    visualizer: object | None
    x0: np.ndarray  # starting plant state
    link_lengths: list


def make_lift_diagram(
    sc: LiftScenario | None = None,
    meshcat=None,
    alpha_deg: float | None = None,
    friction: float | None = None,
    torque_scale: float = 1.0,
    push_force: float | None = None,
    stop=None,
) -> LiftSystem:
    """Plant (discs, table, fingers), constant torques, contact monitor,
    divergence check, loggers, optional Meshcat. The fingers' bases are fixed
    by the design at the grasp's contact angle; `alpha_deg` starts them at
    another angle (same bases, `lift_hand.left_reach`); `friction` replaces
    every disc and link coefficient; `torque_scale` multiplies the torques;
    `push_force` [N] replaces them by those pressing the distal link along the
    contact normal with that force at the start (`lift_hand.push_torques`)."""
    sc = sc or LiftScenario()
    grasp, alpha, designs, poses = lift_start(sc, alpha_deg, friction)
    mu = grasp.finger_contacts[0].friction
    left = grasp.objects[0]
    R = left.radius
    table_top = float(min(o.position[1] - o.radius for o in grasp.objects))
    spec = sc.finger
    pose_l = poses[next(fc.finger for fc in grasp.finger_contacts if fc.object == 0)]

    builder = DiagramBuilder()
    plant, scene_graph = add_plant(builder, sc)
    discs = add_discs(plant, grasp, sc.contact)
    depth = R
    add_table(plant, table_top, sc.table, sc.contact, 4 * depth)
    names = [fc.finger for fc in grasp.finger_contacts]
    for name in names:
        add_lift_finger(plant, name, designs[name], spec, mu, sc.contact, depth)
    plant.Finalize()
    obj_inst = {int(b.model_instance()) for b, _ in discs}
    fingers = [describe_finger(plant, scene_graph, name, obj_inst) for name in names]
    links = [
        [
            plant.GetBodyByName(f"link{k + 1}", plant.GetModelInstanceByName(f"lift::{name}"))
            for k in range(len(spec.link_lengths))
        ]
        for name in names
    ]

    # constant joint torques, in actuator order (right finger mirrored)
    torques = np.asarray(spec.torques, float) * torque_scale
    if push_force is not None:
        torques = push_torques(pose_l, left.position, R, np.radians(alpha), push_force)
    tau = np.zeros(plant.num_actuators())
    Bact = plant.MakeActuationMatrix()
    for f, name in zip(fingers, names):
        sign = designs[name].side
        for k, v in enumerate(f.v):
            a = int(np.flatnonzero(Bact[v])[0])
            tau[a] = sign * torques[k]
    source = builder.AddNamedSystem("constant torques", ConstantVectorSource(tau))
    source.diagram_note = "τ constant from t = 0 (Section X)"
    builder.Connect(source.get_output_port(), plant.get_actuation_input_port())

    finger_pairs = [
        (f"{name}.link{k + 1}-{o.name}", links[j][k], discs[i][0])
        for j, name in enumerate(names)
        for k in range(len(spec.link_lengths))
        for i, o in enumerate(grasp.objects)
    ]
    monitor, check = add_lift_checks(builder, plant, scene_graph, grasp, discs, finger_pairs, sc, stop)
    start = np.array([o.position for o in grasp.objects])
    loggers = add_loggers(
        builder,
        {"state": plant.get_state_output_port(), "tau": source.get_output_port(), "contacts": monitor.contacts_output},
        sc.log_period,
    )
    visualizer = None
    if meshcat is not None:
        pts = np.vstack([p.o for p in poses.values()] + [start + R, start - R])
        lo, hi = pts.min(axis=0) - 0.5 * R, pts.max(axis=0) + np.array([0.5, 1.5]) * R  # room for the rise
        c, w = (lo + hi) / 2, max(hi[0] - lo[0], (hi[1] - lo[1]) * 4 / 3)
        visualizer = add_meshcat(
            builder, scene_graph, meshcat, (c[0] - w / 2, c[0] + w / 2, c[1] - 3 * w / 8, c[1] + 3 * w / 8)
        )
    diagram = builder.Build()
    diagram.set_name("rolldrake_lift")

    x0 = np.zeros(plant.num_multibody_states())
    for (_, j), o in zip(discs, grasp.objects):
        x0[j.position_start() : j.position_start() + 3] = [o.position[0], o.position[1], 0.0]
    base_angles = np.array([designs[name].a[0] for name in names])
    for f, name, a0 in zip(fingers, names, base_angles):
        x0[f.q] = poses[name].q(a0)
    return LiftSystem(
        diagram,
        plant,
        scene_graph,
        grasp,
        alpha,
        [poses[n] for n in names],
        base_angles,
        fingers,
        links,
        discs,
        tau,
        table_top,
        monitor,
        check,
        loggers,
        visualizer,
        x0,
        list(spec.link_lengths),
    )


def add_lift_checks(builder, plant, scene_graph, grasp: Grasp, discs, finger_pairs, sc, stop=None):
    """The contact monitor of a lift run (`finger_pairs`, then the discs' contact and each disc on
    the table) and its divergence check (the discs' distance from their start); returns both."""
    world = plant.world_body()
    oc = grasp.object_contacts[0]
    pairs = list(finger_pairs)
    pairs.append((f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}", discs[oc.i][0], discs[oc.l][0]))
    pairs += [(f"table-{o.name}", world, discs[i][0]) for i, o in enumerate(grasp.objects)]
    monitor = builder.AddNamedSystem("contact monitor", LiftContactMonitor(plant, scene_graph, pairs))
    builder.Connect(plant.get_contact_results_output_port(), monitor.contact_results_input)
    builder.Connect(plant.get_body_poses_output_port(), monitor.poses_input)
    builder.Connect(plant.get_body_spatial_velocities_output_port(), monitor.velocities_input)
    object_q = np.array([j.position_start() + k for _, j in discs for k in range(3)], np.int64)
    start = np.array([o.position for o in grasp.objects])
    check = builder.AddNamedSystem(
        "divergence check", DivergenceCheck(plant, object_q, start, sc.divergence_distance, sc.log_period, stop)
    )
    builder.Connect(plant.get_state_output_port(), check.state_input)
    return monitor, check


def simulate_lift(ls: LiftSystem, sc: LiftScenario, progress: bool = False) -> RunResult:
    """Run to sc.duration (or until the divergence check or a signal ends it;
    the shared loop of `base.advance`); the log holds everything up to then;
    the summary judges the lift (`lift_summary.summarize_lift`)."""
    root, failure, wall = simulate(ls, ls.x0, sc.duration, progress)
    log = collect_lift_log(ls, root)
    return RunResult(log, summarize_lift(ls, sc, log, failure, wall), failure)


def collect_lift_log(ls: LiftSystem, root) -> dict:
    """t, p_B (x, y, phi per object), v_B, q, v (finger joints), tau,
    f_normal, slip_speed (per named contact), table_force (per object),
    other_force, contact_names."""
    t, L = logged_samples(ls.loggers, root)
    n = len(t)
    x = L["state"]
    nq = ls.plant.num_positions()
    oq = np.array([j.position_start() + k for _, j in ls.discs for k in range(3)], np.int64)
    ov = np.array([j.velocity_start() + k for _, j in ls.discs for k in range(3)], np.int64)
    fq = np.concatenate([f.q for f in ls.fingers])
    fv = np.concatenate([f.v for f in ls.fingers])
    K = len(ls.monitor.names)
    c = L["contacts"]
    names = ls.monitor.names
    table = [names.index(f"table-{o.name}") for o in ls.grasp.objects]
    m = ls.grasp.m
    return {
        "t": t,
        "p_B": x[oq].T.reshape(n, m, 3),
        "v_B": x[nq + ov].T.reshape(n, m, 3),
        "q": x[fq].T,
        "v": x[nq + fv].T,
        "tau": L["tau"].T,
        "f_normal": c[:K].T,
        "slip_speed": c[K : 2 * K].T,
        "table_force": c[table].T,
        "other_force": c[2 * K],
        "contact_names": np.array(names),
    }


def write_lift_outputs(
    ls: LiftSystem, sc: LiftScenario, result: RunResult, out_dir, meshcat=None, stop=None
) -> list[str]:
    """log.npz, summary.json, lift.png and (with a Meshcat) replay.html, as
    every run writes them (`output.write_run_outputs`: atomic, a signal on
    `stop` ends the writing between two files); returns the names written."""
    from rolldrake.simulation.outputs.lift_plot import plot_lift

    steps = [("lift.png", lambda p: plot_lift(ls, result.log, result.summary, p))]
    if meshcat is not None:
        steps.append(("replay.html", lambda p: p.write_text(meshcat.StaticHtml())))
    return output.write_run_outputs(result, out_dir, steps, stop)


__all__ = [
    "DEFAULT_LIFT",
    "OUTPUT_FILES",
    "LiftResult",
    "LiftScenario",
    "LiftSystem",
    "check_lift",
    "contact_angle",
    "eq6_check",
    "finger_contact_velocities",
    "lift_grasp",
    "lift_start",
    "lift_verdict",
    "load_lift_scenario",
    "make_lift_diagram",
    "simulate_lift",
    "summarize_lift",
    "write_lift_outputs",
]
