"""The compiled kernels (kernels.py) against the numpy reference (reference.py),
which is written from the plant's own kinematics and dynamics, at random
states of several hands: the Fig. 3(c) SDF hand, generated two- and
three-joint hands, and a chain of three discs."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import GRASPS

from rolldrake.simulation.numerics.kernels import internal_world
from rolldrake.simulation.numerics.reference import Reference
from rolldrake.simulation.plant.generated_hand import GeneratedHand
from rolldrake.simulation.runs.tracking import initial_plant_state, make_tracking_diagram
from rolldrake.simulation.scenario import Scenario, load_scenario

HANDS = {
    "fig3c-sdf": lambda: load_scenario(),
    "fig3c-generated-3": lambda: Scenario(grasp=str(GRASPS / "fig3c.yaml"), generated_hand=GeneratedHand(joints=3)),
    "disc3-generated-3": lambda: Scenario(grasp=str(GRASPS / "disc3.yaml"), generated_hand=GeneratedHand(joints=3)),
    "chain3-generated-2": lambda: Scenario(grasp=str(GRASPS / "chain3.yaml")),
}


@pytest.fixture(scope="module", params=list(HANDS))
def rig(request):
    sc = HANDS[request.param]()
    ts = make_tracking_diagram(sc, None)
    ref = Reference(ts.plant, ts.hand, ts.grasp, ts.zeta)
    return sc, ts, ref, initial_plant_state(ts, sc)


def states(ts, x0, count=3, seed=0):
    """Random states near the start: q perturbed by ~1e-2, velocities ~0.3."""
    rng = np.random.default_rng(seed)
    nq = ts.plant.num_positions()
    for _ in range(count):
        x = x0.copy()
        x[:nq] += rng.normal(scale=1e-2, size=nq)
        x[nq:] = rng.normal(scale=0.3, size=nq)
        yield x, rng


def test_geometry_matches_reference(rig):
    _, ts, ref, x0 = rig
    for x, _ in states(ts, x0):
        g, r = ts.estimator.geometry(x), ref.geometry(x)
        for field in (
            "p_B",
            "pdot_B",
            "theta_dot",
            "u",
            "contact_W",
            "o",
            "pad_origin",
            "pad_dir",
            "pad_s",
            "n_O",
            "D_LB",
            "D_O",
            "B",
            "zeta",
            "zeta_dot",
        ):
            assert np.allclose(getattr(g, field), getattr(r, field), atol=1e-10), field


def test_eq26_matches_reference(rig):
    """J_F, Jbar^T, W and F (hence Mbar_B and hbar_B, with the time derivative
    by finite differences in the reference) for random desired values."""
    sc, ts, ref, x0 = rig
    c = ts.controller
    for x, rng in states(ts, x0):
        g = ts.estimator.geometry(x)
        I_M = len(ts.zeta)
        desired = np.r_[g.zeta + rng.normal(scale=1e-3, size=I_M), rng.normal(scale=1e-2, size=2 * I_M)]
        Jc, JbarT, W, F, _ = c.terms(x, g, desired)
        t = ref.eq26(x, desired, c._gains.kp, c._gains.kv)
        start = ts.hand.start
        for j in range(len(ts.hand.fingers)):
            cols = slice(start[j], start[j + 1])
            assert np.allclose(Jc[:, cols], t["J_F"][2 * j : 2 * j + 2, cols], atol=1e-12)
            assert np.allclose(
                JbarT[:, cols], t["JbarT"][2 * j : 2 * j + 2, cols], rtol=1e-8, atol=1e-8 * np.abs(t["JbarT"]).max()
            )
        assert np.allclose(W, t["W"], atol=1e-12)
        assert np.allclose(F, t["F"], rtol=1e-6, atol=1e-6 * np.abs(t["F"]).max())


def test_eq25_torque_matches_reference(rig):
    """The controller's one-call torque (eq. 26, eq. 25 with a squeeze and
    the self-motion term) against the dense reference."""
    sc, ts, ref, x0 = rig
    c = ts.controller
    for x, rng in states(ts, x0):
        g = ts.estimator.geometry(x)
        I_M = len(ts.zeta)
        desired = np.r_[g.zeta + rng.normal(scale=1e-3, size=I_M), np.zeros(2 * I_M)]
        local = rng.normal(scale=3.0, size=2 * len(ts.hand.fingers))
        theta_0 = x[ts.hand.finger_q] + rng.normal(scale=0.05, size=ts.hand.finger_q.size)
        tau = c._torque(x, g, desired, local, theta_0)
        want = ref.tau(x, desired, c._gains, internal_world(local, g.u), theta_0)
        assert np.allclose(tau, want, rtol=1e-6, atol=1e-6 * np.abs(want).max())


def test_internal_force_qp_matches_reference(rig):
    """The squeeze QP's solution (unique: the cost is strictly convex) from
    the compiled constraint and tangential rows against the reference's own
    program, with the scenario's tangential weight and without it."""
    sc, ts, ref, x0 = rig
    c = ts.controller
    x = x0.copy()
    g = ts.estimator.geometry(x)
    desired = np.r_[g.zeta, np.zeros(2 * len(ts.zeta))]
    f, squeeze = sc.internal_force, c._squeeze
    assert f.tangential_weight > 0 and squeeze.tangential_weight == f.tangential_weight
    got = {}
    for w in (f.tangential_weight, 0.0):
        c._squeeze = squeeze._replace(tangential_weight=w)
        local = c.internal_force_qp(x, g, desired)
        want = ref.internal_force(x, desired, c._gains.kp, c._gains.kv, squeeze.min_normal, f.friction_margin, w)
        assert local is not None and want is not None
        assert np.allclose(internal_world(local, g.u), want, rtol=1e-4, atol=1e-4 * np.abs(want).max())
        got[w] = want
    c._squeeze = squeeze
    # the two objectives differ (N), beyond the 1e-4-relative agreement above: measured 0.0039 N on
    # fig3c-generated-3 with the designed hand (docs/decisions/hand-design.md; over 0.1 N with the fixed shape)
    assert np.abs(got[0.0] - got[f.tangential_weight]).max() > max(2e-3, 2e-4 * np.abs(got[0.0]).max())


def test_eq26_kernel_is_the_paper_form_for_two_joint_fingers():
    """With s_j = 2, Lambda = J^-T M_F J^-1 and Jbar^T = J^-T: the paper's eq. 26."""
    sc = load_scenario()
    ts = make_tracking_diagram(sc, None)
    x = initial_plant_state(ts, sc)
    x[ts.plant.num_positions() :] = np.random.default_rng(5).normal(scale=0.3, size=ts.plant.num_velocities())
    ref = Reference(ts.plant, ts.hand, ts.grasp, ts.zeta)
    t = ref.eq26(x, np.zeros(12), 0 * ts.controller._gains.kp, 0 * ts.controller._gains.kv)
    Ji = np.linalg.inv(t["J_F"])
    assert np.allclose(t["Lambda"], Ji.T @ t["M_F"] @ Ji, rtol=1e-9)
    assert np.allclose(t["JbarT"], Ji.T, atol=1e-9)


def test_kernels_take_named_data():
    """No compiled function takes more than eight arguments: the kernels pass
    named tuples of arrays (numerics/data.py), not long positional lists."""
    import inspect

    from rolldrake.simulation.numerics import contact_map, kernels, planar_dynamics, qp, smallmat
    from rolldrake.simulation.systems import velocity_servo

    seen = 0
    for mod in (kernels, qp, smallmat, contact_map, planar_dynamics, velocity_servo):
        for name, f in vars(mod).items():
            if hasattr(f, "py_func") and f.__module__ == mod.__name__:
                seen += 1
                assert len(inspect.signature(f.py_func).parameters) <= 8, f"{mod.__name__}.{name}"
    assert seen >= 15


def test_kernels_take_named_tuples_and_plain_tuples_alike(rig):
    """numba compiles the kernels (nopython) for the NamedTuples of data.py
    and for plain tuples of their fields (what the systems pass: faster to
    type); both give the same numbers, and the results come back named."""
    from numba.core import types

    from rolldrake.simulation.numerics.data import Eq26Terms, GraspGeometry
    from rolldrake.simulation.numerics.kernels import eq26, grasp_geometry

    _, ts, _, x = rig
    c, est = ts.controller, ts.estimator
    named = GraspGeometry._make(grasp_geometry(x, est.consts, est._zeta_idx))
    plain = est.geometry(x)
    assert type(plain) is GraspGeometry
    assert all(np.array_equal(a, b) for a, b in zip(named, plain))
    desired = np.r_[named.zeta + 1e-3, np.zeros(2 * len(ts.zeta))]
    dyn = c._dynamics.stacked(x)
    t_named = eq26(dyn, c._consts, named, desired, c._gains)
    t_plain = eq26(dyn, c._consts_t, tuple(plain), desired, c._gains_t)
    assert type(t_named) is type(t_plain) is Eq26Terms
    assert all(np.array_equal(a, b) for a, b in zip(t_named, t_plain))
    assert any(isinstance(a, types.BaseNamedTuple) for sig in eq26.signatures for a in sig)
