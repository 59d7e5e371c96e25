"""What every run shares: the scenario fields all runs have (`RunScenario`),
the plant (`add_plant`: the scenario's MultibodyPlantConfig, gravity, the
package map of `make_parser`), the simulator loop (`start_simulator`,
`advance`, both in `simulate`: progress bar, wall-clock limit, a stop on a
signal through the run's checks, a last log sample at the end time judged
like the others), the handles of a run's diagram (`RunSystem`), the
loggers' samples (`logged_samples`) and the result (`RunResult`).

A run is a builder that adds its own systems to these pieces and maps the
logged samples into its log and summary (`tracking`, `experiment`, `lift`);
`output.write_run_outputs` writes them."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import EventStatus

from rolldrake.inputs.paths import PACKAGE_XML
from rolldrake.simulation.plant.objects import ContactParameters


class RunScenario(Protocol):
    """The scenario fields every run has (scenario.Scenario, its
    ExperimentScenario, lift.LiftScenario): the grasp file, the contact
    parameters of every body, gravity, Drake's plant configuration (SAP,
    1 ms by default, `scenario.default_plant`), the simulated time and the
    log period [s]; `source` names the file in errors."""

    grasp: str
    contact: ContactParameters
    gravity: list[float]
    plant: MultibodyPlantConfig
    duration: float
    log_period: float
    source: ClassVar[str]


class RunSystem(Protocol):
    """The handles every run's diagram has (tracking.TrackingSystem,
    lift.LiftSystem): the diagram, its plant, its run checks (a
    systems.checks.PeriodicCheck), its loggers by name ("state" among them)
    and the Meshcat visualizer or None."""

    diagram: object
    plant: object
    checks: object
    loggers: dict
    visualizer: object | None


@dataclass
class RunResult:
    """A run's log (arrays on the log sample times), its summary (what
    summary.json holds) and its failure (one line, None if it ran to the end)."""

    log: dict
    summary: dict
    failure: str | None


def make_parser(plant) -> Parser:
    """A Parser that resolves package://rolldrake/... to the shipped models."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    return parser


def add_plant(builder, sc: RunScenario):
    """MultibodyPlant (sc.plant) and SceneGraph in the builder, gravity set
    (sc.gravity); the run adds its bodies and finalizes it."""
    plant, scene_graph = AddMultibodyPlant(sc.plant, builder)
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(sc.gravity, float))
    return plant, scene_graph


class ProgressBar:
    """A simulator monitor drawing a progress bar on stderr (interactive runs only)."""

    def __init__(self, duration: float):
        self.duration, self.next, self.wall0 = duration, 0.0, time.perf_counter()

    def __call__(self, root) -> EventStatus:
        t = root.get_time()
        if t >= self.next:
            self.next += self.duration / 30
            bar = "#" * int(30 * min(t / self.duration, 1.0) + 1e-9)
            sys.stderr.write(f"\r[{bar:<30}] t = {t:5.3f} s  wall {time.perf_counter() - self.wall0:5.1f} s")
        return EventStatus.DidNothing()


class WallClockLimit:
    """A simulator monitor ending the run at a wall-clock time (time.perf_counter()),
    e.g. a sweep's per-cell timeout; chains another monitor (the progress bar)."""

    def __init__(self, deadline: float, diagram, then=None):
        self.deadline, self.diagram, self.then = deadline, diagram, then

    def __call__(self, root) -> EventStatus:
        if time.perf_counter() > self.deadline:
            return EventStatus.ReachedTermination(
                self.diagram, f"timeout at t = {root.get_time():.3f} s (wall-clock limit)"
            )
        return self.then(root) if self.then is not None else EventStatus.DidNothing()


def start_simulator(
    diagram, plant, x0: np.ndarray, duration: float, progress: bool = False, deadline: float | None = None
) -> Simulator:
    """A Simulator of the diagram with the plant at state x0, initialized
    (with a progress bar as its monitor when asked, and a wall-clock limit at
    `deadline`, a time.perf_counter() value)."""
    simulator = Simulator(diagram)
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), x0)
    monitor = ProgressBar(duration) if progress else None
    if deadline is not None:
        monitor = WallClockLimit(deadline, diagram, monitor)
    if monitor is not None:
        simulator.set_monitor(monitor)
    simulator.Initialize()
    return simulator


def advance(
    simulator: Simulator,
    diagram,
    duration: float,
    state_logger,
    checks=None,
    progress: bool = False,
    visualizer=None,
) -> tuple[str | None, float]:
    """Run to `duration`, or until the run's checks (a systems.checks
    PeriodicCheck: its rules, or a stop.StopRequest's signal) end it, a
    solver error, Ctrl-C or the wall-clock limit. Without a failure, a last
    sample at the end time when the log period does not reach it, judged by
    `checks.failure`. Returns (failure or None, wall time of the run [s])."""
    root = simulator.get_mutable_context()
    failure = None
    wall0 = time.perf_counter()
    try:
        status = simulator.AdvanceTo(duration)
        if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
            failure = status.message()
    except RuntimeError as e:  # e.g. the contact solver fails once the state has blown up
        failure = f"diverged at t = {root.get_time():.3f} s: {' '.join(str(e).split())}"
    except KeyboardInterrupt:
        failure = f"interrupted at t = {root.get_time():.3f} s"
    wall = time.perf_counter() - wall0
    times = state_logger.FindLog(root).sample_times()
    if failure is None and (not len(times) or times[-1] < root.get_time() - 1e-9):
        diagram.ForcedPublish(root)  # a last sample at the end time, judged like the others
        if checks is not None:
            failure = checks.failure(checks.GetMyContextFromRoot(root))
    if progress:
        sys.stderr.write("\n")
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
    return failure, wall


def simulate(
    rs: RunSystem, x0: np.ndarray, duration: float, progress: bool = False, deadline: float | None = None
) -> tuple[object, str | None, float]:
    """The run from state x0 to `duration` (`start_simulator`, `advance`),
    recorded for replay.html when it has a visualizer. Returns (the root
    context at the end, failure or None, wall time [s])."""
    if rs.visualizer is not None:
        rs.visualizer.StartRecording()
    simulator = start_simulator(rs.diagram, rs.plant, x0, duration, progress, deadline)
    failure, wall = advance(simulator, rs.diagram, duration, rs.loggers["state"], rs.checks, progress, rs.visualizer)
    return simulator.get_mutable_context(), failure, wall


def logged_samples(loggers: dict, root) -> tuple[np.ndarray, dict]:
    """The sample times of the `state` logger and every logger's data on
    them (one column per sample)."""
    L = {k: lg.FindLog(root) for k, lg in loggers.items()}
    t = L["state"].sample_times()
    return t, {k: log.data()[:, : len(t)] for k, log in L.items()}
