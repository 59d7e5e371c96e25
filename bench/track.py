#!/usr/bin/env python
"""Benchmark of the tracking run (run by hand):  python bench/track.py [--repeat N]

In one run, side by side:
  * wall time of the 1 s tracking simulation (estimator + eq. 25 controller in
    Python, loggers on, no Meshcat) for point and hydroelastic contact;
  * the same plant in the same grasp held by Drake's built-in PD-controlled
    joint actuators (no Python in the loop): the cost floor of the plant;
  * the per-call cost of the controller and of the estimator (median).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from rolldrake.grasp import load_grasp
from rolldrake.hand import add_hand_and_objects, describe_hand, resolve
from rolldrake.scenario import load_scenario
from rolldrake.simulation import make_simulator, make_tracking_diagram


def tracking_wall(sc):
    """Wall time of one tracking run, and its logged (t, tau, state)."""
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    t0 = time.perf_counter()
    sim.AdvanceTo(sc.duration)
    wall = time.perf_counter() - t0
    root = sim.get_context()
    tau, state = (ts.loggers[k].FindLog(root) for k in ("tau", "state"))
    return wall, (tau.sample_times(), tau.data(), state.data())


def pd_wall(sc, run) -> tuple[float, int]:
    """The same plant in the same grasp with no Python in the loop: the tracking
    run replayed by Drake's built-in PD-controlled joint actuators, which follow
    its logged joint trajectory with its logged torques as feed-forward
    (TrajectorySources, all C++). Returns the wall time and the number of
    contacts at the end (five, as in the tracking run)."""
    t, tau, state = run
    grasp = load_grasp(resolve(sc.grasp))
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(sc.plant, builder)
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(sc.gravity))
    add_hand_and_objects(plant, sc.hand, sc.object_model, grasp)
    for a in range(plant.num_actuators()):
        plant.get_joint_actuator(JointActuatorIndex(a)).set_controller_gains(PdControllerGains(p=30.0, d=0.3))
    plant.Finalize()
    hand = describe_hand(plant, grasp)
    nq = plant.num_positions()
    for f in hand.fingers:
        rows = list(f.joint_q) + [nq + v for v in f.joint_v]
        src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, state[rows])))
        builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(f.link2.model_instance()))
    ff = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t, tau)))
    builder.Connect(ff.get_output_port(), plant.get_actuation_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetPositionsAndVelocities(ctx, state[:, 0])
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(min(sc.duration, t[-1]))
    wall = time.perf_counter() - t0
    results = plant.get_contact_results_output_port().Eval(ctx)
    n = results.num_point_pair_contacts() + results.num_hydroelastic_contacts()
    return wall, n


def per_call(sc, repeat=2000) -> tuple[float, float]:
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    root = sim.get_mutable_context()
    ctx = ts.plant.GetMyMutableContextFromRoot(root)
    sim.AdvanceTo(0.3)
    x = ts.plant.GetPositionsAndVelocities(ctx)
    c_ctx = ts.controller.GetMyContextFromRoot(root)
    out = ts.controller.tau_output.Allocate().get_mutable_value()

    def med(fn):
        for _ in range(50):
            fn()
        t = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            t.append(time.perf_counter() - t0)
        return statistics.median(t)

    return med(lambda: ts.controller._calc_tau(c_ctx, out)), med(lambda: ts.estimator.geometry(x))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"{'contact':<13} {'tracking [s]':>12} {'PD floor [s]':>12} {'ratio':>6} {'x real time':>11}  (1 s simulated, medians of {args.repeat} interleaved runs; ratio = median of per-pair ratios)")
    for model in ("point", "hydroelastic"):
        sc = load_scenario(contact_model=model)
        tracks, floors, ratios = [], [], []
        for _ in range(args.repeat):  # interleaved, so a drift of the machine's speed hits both
            t, run = tracking_wall(sc)
            f, n_contacts = pd_wall(sc, run)
            tracks.append(t)
            floors.append(f)
            ratios.append(t / f)
        track, floor, ratio = (statistics.median(v) for v in (tracks, floors, ratios))
        print(f"{model:<13} {track:>12.3f} {floor:>12.3f} {ratio:>6.2f} {sc.duration / track:>11.2f}  (PD run ends with {n_contacts} contacts)")
    ctl, est = per_call(load_scenario())
    print(f"controller _calc_tau per call: {ctl * 1e6:.1f} us (median); estimator geometry: {est * 1e6:.1f} us")


if __name__ == "__main__":
    main()
