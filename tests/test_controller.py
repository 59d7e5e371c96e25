"""The compiled kernels of the control loop against dense numpy forms built
from the plant: eq. 26 (M_bar_B, h_bar_B with a finite-difference time
derivative), eq. 25, and the small-matrix helpers."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from rolldrake.controller import eq25, internal_world
from rolldrake.scenario import load_scenario
from rolldrake.simulation import initial_object_poses, initial_state, make_tracking_diagram
from rolldrake.smallmat import matmul, matvec, null_space, solve, tmatmul, tmatvec


def test_small_matrix_helpers_match_numpy():
    rng = np.random.default_rng(0)
    for n, k, m in [(1, 1, 1), (4, 4, 2), (6, 6, 4), (8, 3, 5), (14, 14, 14)]:
        A, B = rng.normal(size=(n, k)), rng.normal(size=(k, m))
        C, x = rng.normal(size=(n, m)), rng.normal(size=k)
        assert np.allclose(matmul(A, B), A @ B, atol=1e-12)
        assert np.allclose(tmatmul(A, C), A.T @ C, atol=1e-12)
        assert np.allclose(matvec(A, x), A @ x, atol=1e-12)
        assert np.allclose(tmatvec(A, C[:, 0]), A.T @ C[:, 0], atol=1e-12)
        S = rng.normal(size=(n, n))
        S[0], S[-1] = S[-1].copy(), S[0] * 1e-3  # needs pivoting
        assert np.allclose(solve(S, C), np.linalg.solve(S, C), atol=1e-9)
    for r, n in [(1, 2), (4, 8), (3, 12), (6, 6)]:
        W = rng.normal(size=(r, n))
        N = null_space(W)
        assert N.shape == (n, n - r)
        assert np.allclose(N.T @ N, np.eye(n - r), atol=1e-12)
        assert np.allclose(W @ N, 0, atol=1e-12)
        V = np.linalg.svd(W)[2][r:].T  # the same subspace as numpy's SVD basis
        assert np.allclose(N @ N.T, V @ V.T, atol=1e-12)
    singular = np.zeros((3, 3))
    assert not np.all(np.isfinite(solve(singular, np.eye(3))))  # no exception: the run's checks report it


@pytest.fixture(scope="module")
def rig():
    sc = load_scenario()
    ts = make_tracking_diagram(sc, None)
    x = initial_state(ts.plant, ts.hand, ts.grasp, initial_object_poses(ts, sc))
    return ts, x


def dense_J_F(ts, x, geom):
    """Block-diagonal J_F (eq. 23) from the plant's Jacobians at the contact points."""
    plant = ts.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, x)
    n = len(ts.hand.fingers)
    J = np.zeros((2 * n, 2 * n))
    for j, f in enumerate(ts.hand.fingers):
        p = np.array([[geom.pad_s[j]], [0.0], [0.0]])
        Jv = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, f.link2.body_frame(), p, plant.world_frame(), plant.world_frame()
        )
        J[2 * j : 2 * j + 2, 2 * j : 2 * j + 2] = Jv[:2, list(f.joint_v)]
    return J, ctx


def test_eq26_matches_dense_form_with_finite_difference_derivative(rig):
    """M_bar_B and h_bar_B of eq. 26 from the plant's M, C v - tau_g and J_F,
    with d/dt(J_F^-1 D_LB) p_B_dot by central differences along q_dot; finger
    rates consistent with eq. 23, theta_dot = J_F^-1 D_LB p_B_dot."""
    ts, x = rig
    plant, est, c = ts.plant, ts.estimator, ts.controller
    nq = plant.num_positions()
    fv, ov = c._fv, c._ov
    rng = np.random.default_rng(7)

    def G(q):
        xx = np.r_[q, np.zeros(nq)]
        g = est.geometry(xx)
        return np.linalg.solve(dense_J_F(ts, xx, g)[0], g.D_LB)

    q = x[:nq].copy()
    v = np.zeros(nq)
    v[ov] = rng.normal(scale=0.3, size=ov.size)
    v[fv] = G(q) @ v[ov]
    xs = np.r_[q, v]
    g = est.geometry(xs)
    J_F, ctx = dense_J_F(ts, xs, g)
    M = plant.CalcMassMatrix(ctx)
    h = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
    M_F, M_B, h_F, h_B = M[np.ix_(fv, fv)], M[np.ix_(ov, ov)], h[fv], h[ov]
    eps = 1e-6
    dG_p = (G(q + eps * v) - G(q - eps * v)) @ v[ov] / (2 * eps)
    B, D = g.B, g.D_LB
    Ji = np.linalg.inv(J_F)
    Mbar = B.T @ (M_B + D.T @ Ji.T @ M_F @ Ji @ D) @ B
    hbar = B.T @ h_B + B.T @ D.T @ Ji.T @ (M_F @ dG_p + h_F)
    I_M = B.shape[1]
    held = np.r_[g.zeta, g.zeta_dot]  # zero error: F = M_bar zeta_dd_d + h_bar
    _, W, F0, _ = c.terms(xs, g, np.r_[held, np.zeros(I_M)])
    assert np.allclose(F0, hbar, rtol=1e-6, atol=1e-6 * np.abs(hbar).max())
    assert np.allclose(W, (D @ B).T, atol=1e-12)
    for k in range(I_M):
        _, _, Fk, _ = c.terms(xs, g, np.r_[held, np.eye(I_M)[k]])
        assert np.allclose(Fk - F0, Mbar[:, k], rtol=1e-9, atol=1e-9)
    # the gains act on the errors: F = M_bar (-K_V e_dot - K_P e) + h_bar
    e, e_dot = rng.normal(size=I_M) * 1e-3, rng.normal(size=I_M) * 1e-2
    _, _, Fe, _ = c.terms(xs, g, np.r_[g.zeta - e, g.zeta_dot - e_dot, np.zeros(I_M)])
    assert np.allclose(Fe, Mbar @ (-c._kv * e_dot - c._kp * e) + hbar, rtol=1e-6, atol=1e-6)


def test_eq25_torque_realizes_F_and_keeps_the_internal_part(rig):
    """tau = J_F^T f with W f = F and f - f_int in range(W^T) (the least-squares
    W^+ F plus the projection of f_int onto Ker W)."""
    ts, x = rig
    c, g = ts.controller, ts.estimator.geometry(x)
    rng = np.random.default_rng(2)
    J, W, F, _ = c.terms(x, g, np.r_[g.zeta + 1e-3, np.zeros(8)])
    local = rng.normal(size=8)
    f_int = internal_world(local, g.u)
    u = eq25(J, W, F, f_int, c._act_of_fv, c._nu)
    J_F, _ = dense_J_F(ts, x, g)
    tau_f = np.empty(8)
    tau_f[:] = u[c._act_of_fv]
    f = np.linalg.solve(J_F.T, tau_f)
    assert np.allclose(W @ f, F, atol=1e-9)
    N = np.linalg.svd(W)[2][W.shape[0] :].T
    assert np.allclose(N.T @ (f - f_int), 0, atol=1e-9)
    # internal_world: normal component along -u, tangential along its perpendicular
    fi = f_int.reshape(-1, 2)
    assert np.allclose((fi * -g.u).sum(1), local[0::2])
    assert np.allclose(fi[:, 0] * g.u[:, 1] - fi[:, 1] * g.u[:, 0], local[1::2])


def test_controller_tau_is_eq25_of_its_inputs():
    """The LeafSystem's one-call torque equals eq25(eq26(...)) on its inputs."""
    from rolldrake.simulation import make_simulator

    sc = load_scenario()
    sc.duration = 0.05
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    sim.AdvanceTo(0.05)
    c = ts.controller
    ctx = c.GetMyContextFromRoot(sim.get_context())
    x, g, desired = c.state_input.Eval(ctx), c.geometry_input.Eval(ctx), c.desired_input.Eval(ctx)
    local = ctx.get_discrete_state(c._f_int).value()
    assert np.abs(local).max() > 1.0  # the QP's squeeze is in use
    J, W, F, _ = c.terms(x, g, desired)
    expected = eq25(J, W, F, internal_world(local, g.u), c._act_of_fv, c._nu)
    assert np.allclose(c.tau(ctx), expected, rtol=1e-12, atol=1e-12)


def test_contact_monitor_matches_plant_kinematics():
    """Hydroelastic: the monitor's normal force and slip speed per contact equal
    F_Ac . n and the tangential part of the relative velocity of the two bodies
    at the patch centroid, computed here from the plant's poses and spatial
    velocities (independent of the monitor's closed-form kinematics)."""
    from rolldrake.simulation import make_simulator

    sc = load_scenario(contact_model="hydroelastic")
    sc.duration = 0.1
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    sim.AdvanceTo(0.1)
    root = sim.get_context()
    plant, mon = ts.plant, ts.monitor
    pctx = plant.GetMyContextFromRoot(root)
    out = mon.contacts_output.Eval(mon.GetMyContextFromRoot(root))
    k = len(mon.names)
    results = plant.get_contact_results_output_port().Eval(pctx)
    inspector = ts.scene_graph.model_inspector()
    pads = {int(f.link2.index()): f.link2 for f in ts.hand.fingers}
    fn, slip = np.zeros(k), np.zeros(k)
    assert results.num_hydroelastic_contacts() == k
    for c in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(c)
        s = info.contact_surface()
        A, B = (plant.GetBodyFromFrameId(inspector.GetFrameId(g)) for g in (s.id_M(), s.id_N()))
        slot = mon._slot[(int(A.index()), int(B.index()))]
        p = s.centroid()
        vel = []
        for body in (A, B):
            X = plant.EvalBodyPoseInWorld(pctx, body)
            vel.append(plant.EvalBodySpatialVelocityInWorld(pctx, body).Shift(p - X.translation()).translational())
        pad = pads.get(int(A.index()), pads.get(int(B.index())))
        if pad is not None:
            n = plant.EvalBodyPoseInWorld(pctx, pad).rotation().matrix()[:, 1]  # pad normal: link y axis
        else:
            n = plant.EvalBodyPoseInWorld(pctx, A).translation() - plant.EvalBodyPoseInWorld(pctx, B).translation()
            n /= np.linalg.norm(n)
        dv = vel[0] - vel[1]
        fn[slot] = abs(info.F_Ac_W().translational() @ n)
        slip[slot] = np.linalg.norm(dv - (dv @ n) * n)
    assert np.all(fn > 1.0)
    assert np.allclose(out[:k], fn, rtol=1e-9)
    assert np.allclose(out[k:], slip, rtol=1e-6, atol=1e-12)
