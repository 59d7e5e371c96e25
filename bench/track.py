#!/usr/bin/env python
"""Benchmark of the tracking run (run by hand):  python bench/track.py [--repeat N]

In one run, interleaved, for point and hydroelastic contact:
  * wall time of the 1 s tracking simulation (estimator + eq. 25 controller in
    Python with compiled kernels, loggers on, no Meshcat) at the default rates
    and at 500 Hz eq. 25 / 250 Hz logging;
  * the PD floor: the same plant in the same grasp replaying the default run's
    logged joint trajectory and torques through Drake's built-in PD actuators
    (no Python in the loop), the cost floor of the plant;
then the warm per-call cost (median) of the controller, the estimator, the
squeeze QP and the contact monitor.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from rolldrake.analysis.grasp import load_grasp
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


def per_call(sc, repeat=2000) -> dict:
    """Median warm cost of one call of each piece, 0.3 s into the run."""
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    root = sim.get_mutable_context()
    sim.AdvanceTo(0.3)
    x = ts.plant.GetPositionsAndVelocities(ts.plant.GetMyContextFromRoot(root))
    c, c_ctx = ts.controller, ts.controller.GetMyContextFromRoot(root)
    geom = ts.estimator.geometry(x)
    desired = c.desired_input.Eval(c_ctx)
    m_ctx = ts.monitor.GetMyContextFromRoot(root)
    m_out = ts.monitor.contacts_output.Allocate().get_mutable_value()

    def med(fn, n=repeat):
        for _ in range(50):
            fn()
        t = []
        for _ in range(n):
            t0 = time.perf_counter()
            fn()
            t.append(time.perf_counter() - t0)
        return statistics.median(t)

    return {
        "controller (eq. 25 torque)": med(lambda: c.tau(c_ctx)),
        "estimator (geometry)": med(lambda: ts.estimator.geometry(x)),
        "internal-force QP": med(lambda: c.internal_force_qp(x, geom, desired), repeat // 10),
        "contact monitor": med(lambda: ts.monitor._calc(m_ctx, m_out)),
    }


def variant(sc, control_period, log_period):
    sc = copy.deepcopy(sc)
    sc.control_period, sc.log_period = control_period, log_period
    return sc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"1 s simulated; medians of {args.repeat} interleaved runs; ratio = median of per-run ratios to the PD floor")
    print(f"{'contact':<13} {'run':<34} {'wall [s]':>8} {'ratio':>6} {'x real time':>11}")
    for model in ("point", "hydroelastic"):
        sc = load_scenario(contact_model=model)
        runs = {
            f"default ({1 / sc.control_period:.0f} Hz eq. 25, {1 / sc.log_period:.0f} Hz log)": sc,
            "500 Hz eq. 25, 250 Hz log": variant(sc, 0.002, 0.004),
        }
        walls = {k: [] for k in runs}
        ratios = {k: [] for k in runs}
        floors, contacts = [], []
        tracking_wall(sc)  # load the compiled kernels
        for _ in range(args.repeat):  # interleaved, so a drift of the machine's speed hits all alike
            w = {}
            for name, s in runs.items():
                w[name], run = tracking_wall(s)
                if s is sc:
                    f, n = pd_wall(sc, run)
            floors.append(f)
            contacts.append(n)
            for name in runs:
                walls[name].append(w[name])
                ratios[name].append(w[name] / f)
        floor = statistics.median(floors)
        print(f"{model:<13} {'PD floor (replay, no Python)':<34} {floor:>8.3f} {1.0:>6.2f} {1 / floor:>11.2f}  ({min(contacts)}-{max(contacts)} contacts at the end)")
        for name in runs:
            wall = statistics.median(walls[name])
            print(f"{model:<13} {name:<34} {wall:>8.3f} {statistics.median(ratios[name]):>6.2f} {1 / wall:>11.2f}")
    for name, t in per_call(load_scenario()).items():
        print(f"{name:<28} {t * 1e6:7.1f} us per call (median, warm, point contact)")


if __name__ == "__main__":
    main()
