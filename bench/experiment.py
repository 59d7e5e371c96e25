#!/usr/bin/env python
"""Benchmark of the Section IX experiment (run by hand):  python bench/experiment.py [--repeat N]

Interleaved, for point and hydroelastic contact: the CPU time of the default
1.5 s run (models/scenarios/sec9.yaml: eq. 28 in Python with a compiled
kernel at 250 Hz, Drake's PD actuators as the servo, loggers and run checks,
no Meshcat), with and without feed-forward, against its PD floor: the same
plant with the same PD-controlled actuators replaying the run's logged joint
trajectory (desired positions and velocities, as bench/track.py's floor
does; no Python in the loop). Ratio = median of per-run ratios to the floor.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import sys
import time
from pathlib import Path

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rolldrake.simulation.runs.builders import add_plant_with_hand_and_objects, load_run_grasp  # noqa: E402
from rolldrake.simulation.runs.experiment import load_experiment, make_experiment_diagram  # noqa: E402
from rolldrake.simulation.runs.tracking import make_simulator  # noqa: E402
from rolldrake.simulation.systems.velocity_servo import set_servo_gains  # noqa: E402


def experiment_cpu(sc):
    """CPU time of one experiment run and its logged (t, state)."""
    es = make_experiment_diagram(sc, None)
    sim = make_simulator(es, sc)
    t0 = time.process_time()
    sim.AdvanceTo(sc.duration)
    cpu = time.process_time() - t0
    log = es.loggers["state"].FindLog(sim.get_context())
    return cpu, (log.sample_times(), log.data())


def pd_floor_cpu(sc, run) -> tuple[float, int]:
    """The same plant, the same PD-controlled actuators (servo gains), following
    the run's logged joint states through TrajectorySources (all C++)."""
    t, state = run
    grasp, _ = load_run_grasp(sc)
    builder = DiagramBuilder()
    plant, _, hand = add_plant_with_hand_and_objects(
        builder, sc, grasp, customize=lambda p: set_servo_gains(p, sc.servo.kp, sc.servo.kd)
    )
    nq = plant.num_positions()
    for f in hand.fingers:
        rows = list(f.q) + [nq + v for v in f.v]
        src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, state[rows])))
        builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(f.distal.model_instance()))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetPositionsAndVelocities(ctx, state[:, 0])
    sim.Initialize()
    t0 = time.process_time()
    sim.AdvanceTo(min(sc.duration, t[-1]))
    cpu = time.process_time() - t0
    results = plant.get_contact_results_output_port().Eval(ctx)
    return cpu, results.num_point_pair_contacts() + results.num_hydroelastic_contacts()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(
        f"Section IX experiment, {load_experiment().duration:g} s simulated; medians of {args.repeat} interleaved runs"
    )
    print(f"{'contact':<13} {'run':<36} {'cpu [s]':>8} {'ratio':>6} {'x real time':>11}")
    for model in ("point", "hydroelastic"):
        sc = load_experiment(contact_model=model)
        ff = copy.deepcopy(sc)
        ff.eq28.feed_forward = True
        runs = {f"eq. 28 ({1 / sc.control_period:.0f} Hz command, 1 kHz servo)": sc, "feed-forward variant": ff}
        cpus = {k: [] for k in runs}
        ratios = {k: [] for k in runs}
        floors, contacts = [], []
        experiment_cpu(sc)  # load the compiled kernels
        for _ in range(args.repeat):
            c = {}
            for name, s in runs.items():
                c[name], run = experiment_cpu(s)
                if s is sc:
                    f, n = pd_floor_cpu(sc, run)
            floors.append(f)
            contacts.append(n)
            for name in runs:
                cpus[name].append(c[name])
                ratios[name].append(c[name] / f)
        floor = statistics.median(floors)
        print(
            f"{model:<13} {'PD floor (replay, no Python)':<36} {floor:>8.3f} {1.0:>6.2f} {sc.duration / floor:>11.2f}  "
            f"({min(contacts)}-{max(contacts)} contacts at the end)",
            flush=True,
        )
        for name in runs:
            cpu = statistics.median(cpus[name])
            print(
                f"{model:<13} {name:<36} {cpu:>8.3f} {statistics.median(ratios[name]):>6.2f} "
                f"{sc.duration / cpu:>11.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
