"""The rolling constraints integrated from the joints alone, compiled with
numba: what `systems.joint_estimator.JointZetaEstimator` computes at every
plant step.

Under pure rolling the finger's material point at the contact moves with the
object's (eq. 23, planar rows): J_F theta_dot = D_LB p_B_dot, and the objects
roll on each other, D_O p_B_dot = 0 (eq. 3). Every p_B_dot with D_O p_B_dot =
0 is B zeta_dot (eq. 6: B spans Ker D_O whatever E_B picks), so

    p_B_dot = B L^+ J_F theta_dot,   L = D_LB B                         (eq. 6)

the least-squares solution of [D_LB; D_O] p_B_dot = [J_F theta_dot; 0] with
the rows of D_O kept exactly; unique under Condition 1 (Ker L empty).
D_LB, D_O, B and the contact points come from `kernels.grasp_geometry` at the
estimated state: a disc touches a pad at the foot of the perpendicular from
its centre (Montana's contact kinematics of a circle on a line,
docs/decisions/montana-forms.md, `analysis/montana.py`), another disc on the
line of centres.

`rolling_step` integrates one increment of the joint angles (the encoders'
reading from one plant step to the next) with the midpoint rule, then,
optionally, projects p_B back onto the contact manifold (`project_contacts`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rolldrake.simulation.numerics.data import GraspConsts, GraspGeometry
from rolldrake.simulation.numerics.kernels import grasp_geometry
from rolldrake.simulation.numerics.smallmat import matmul, matvec, solve, tmatmul, tmatvec

#: The eigenvalues of G^T G below this fraction of the largest are directions
#: `project_contacts` leaves alone: the contacts can be dependent (Fig. 3(c):
#: five on four centre coordinates), never constrain an angle, and some
#: directions only to second order (Section IX's discs side by side). 0.1: a
#: direction is corrected when its gradient is at least 0.32 of the best
#: determined one's, so an inconsistency g of the gaps moves it by at most
#: about 3 g (1e-2 let Section IX's hydroelastic run slip at 0.78 s, its right
#: disc's estimate 1.8 mm off; Fig. 6 is the same with either).
PROJECTION_CUTOFF = 1e-1


@njit(cache=True, error_model="numpy")
def contact_point_velocities(geom, start, dtheta):
    """J_F dtheta (2n): per finger j the velocity of its material point at the
    contact P_j, sum_k dtheta_k z x (P_j - o_k) (eq. 22-23 in the plane)."""
    g = GraspGeometry(*geom)
    P, o = g.contact_W, g.o
    n = P.shape[0]
    out = np.zeros(2 * n)
    for j in range(n):
        for k in range(start[j], start[j + 1]):
            out[2 * j] -= (P[j, 1] - o[k, 1]) * dtheta[k]
            out[2 * j + 1] += (P[j, 0] - o[k, 0]) * dtheta[k]
    return out


@njit(cache=True, error_model="numpy")
def object_rates(state, consts, zeta_idx, dtheta):
    """p_B_dot = B L^+ J_F dtheta at `state` (eq. 6 with L = D_LB B): the
    objects' motion that rolling gives to the joint motion dtheta (a rate
    or, to first order, an increment). L^+ from the normal equations
    L^T L zeta_dot = L^T J_F dtheta (L has full column rank under Condition 1)."""
    c = GraspConsts(*consts)
    geom = grasp_geometry(state, consts, zeta_idx)
    g = GraspGeometry(*geom)
    v = contact_point_velocities(geom, c.start, dtheta)
    L = matmul(g.D_LB, g.B)
    rhs = tmatvec(L, v).reshape(-1, 1)
    zeta_dot = solve(tmatmul(L, L), rhs)[:, 0]
    return matvec(g.B, zeta_dot)


@njit(cache=True, error_model="numpy")
def contact_gaps(state, consts):
    """The contact constraints at `state` and their gradients in p_B: per
    finger j on disc i the gap (c_i - O_j) . n_j - R_i (n_j the pad's outward
    normal, O_j the distal frame origin), per object contact t between discs i,
    l the gap |c_i - c_l| - R_i - R_l. Returns (gaps (n + r), G ((n + r) x 3m))."""
    c = GraspConsts(*consts)
    q = state[: c.nq]
    p = q[c.obj_q]
    fq, start, base, links, fobj, R = c.fq, c.start, c.base, c.links, c.fobj, c.R
    n, r, m = fobj.size, c.pi.size, R.size
    gaps, G = np.empty(n + r), np.zeros((n + r, 3 * m))
    for j in range(n):
        x, y, th = base[j, 0], base[j, 1], base[j, 2]
        for k in range(start[j], start[j + 1]):
            th += q[fq[k]]
            cs, sn = np.cos(th), np.sin(th)
            x, y = x + cs * links[k, 0] - sn * links[k, 1], y + sn * links[k, 0] + cs * links[k, 1]
            th += links[k, 2]
        nx, ny = -np.sin(th), np.cos(th)  # the distal +y axis: the pad's outward normal
        i = fobj[j]
        gaps[j] = (p[3 * i] - x) * nx + (p[3 * i + 1] - y) * ny - R[i]
        G[j, 3 * i], G[j, 3 * i + 1] = nx, ny
    for t in range(r):
        i, l = c.pi[t], c.pl[t]
        dx, dy = p[3 * i] - p[3 * l], p[3 * i + 1] - p[3 * l + 1]
        d = np.sqrt(dx * dx + dy * dy)
        gaps[n + t] = d - R[i] - R[l]
        G[n + t, 3 * i], G[n + t, 3 * i + 1] = dx / d, dy / d
        G[n + t, 3 * l], G[n + t, 3 * l + 1] = -dx / d, -dy / d
    return gaps, G


@njit(cache=True, error_model="numpy")
def symmetric_eigen(A):
    """(eigenvalues, eigenvectors as columns) of a small symmetric matrix:
    cyclic Jacobi rotations (numba's np.linalg.eigh needs LAPACK, see
    `smallmat`)."""
    n = A.shape[0]
    A = A.copy()
    V = np.eye(n)
    for _ in range(100):
        off, scale = 0.0, 0.0
        for p in range(n):
            scale += A[p, p] * A[p, p]
            for q in range(p + 1, n):
                off += A[p, q] * A[p, q]
        if off <= 1e-30 * max(scale, 1e-300):
            break
        for p in range(n):
            for q in range(p + 1, n):
                if A[p, q] == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * A[p, q])
                t = (1.0 if theta >= 0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
                cs = 1.0 / np.sqrt(t * t + 1.0)
                sn = t * cs
                for k in range(n):  # A <- A J (columns p, q)
                    akp, akq = A[k, p], A[k, q]
                    A[k, p], A[k, q] = cs * akp - sn * akq, sn * akp + cs * akq
                for k in range(n):  # A <- J^T A (rows p, q)
                    apk, aqk = A[p, k], A[q, k]
                    A[p, k], A[q, k] = cs * apk - sn * aqk, sn * apk + cs * aqk
                for k in range(n):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p], V[k, q] = cs * vkp - sn * vkq, sn * vkp + cs * vkq
    w = np.empty(n)
    for p in range(n):
        w[p] = A[p, p]
    return w, V


@njit(cache=True, error_model="numpy")
def project_contacts(state, consts, iterations):
    """p_B moved (in place in `state`) onto the contact manifold of the joint
    angles in `state`: `iterations` Gauss-Newton steps of least norm on the
    gaps of `contact_gaps` (every pad tangent to its disc, every listed pair of
    discs touching), dp = -sum_i v_i (v_i . G^T gaps) / lambda_i over the
    eigenpairs of G^T G with lambda_i > PROJECTION_CUTOFF * lambda_max. The
    directions the contacts hardly determine are left to the integration: for
    a compliant grasp the gaps are inconsistent (the pads press into the
    discs), and their least squares along such a direction lies far off
    (two discs side by side: the pair's gap is second order in their height
    difference; without the cutoff Section IX's right disc ran 7.5 mm off in
    0.1 s, docs/decisions/zeta-sensing.md). The angles phi are not
    constrained (their columns of G are zero) and stay as integrated."""
    c = GraspConsts(*consts)
    nB = c.obj_q.size
    for _ in range(iterations):
        gaps, G = contact_gaps(state, consts)
        w, V = symmetric_eigen(tmatmul(G, G))
        b = tmatvec(G, gaps)
        top = 0.0
        for a in range(nB):
            top = max(top, w[a])
        dp = np.zeros(nB)
        for a in range(nB):
            if w[a] > PROJECTION_CUTOFF * top:
                f = 0.0
                for k in range(nB):
                    f += V[k, a] * b[k]
                for k in range(nB):
                    dp[k] += V[k, a] * f / w[a]
        for a in range(nB):
            state[c.obj_q[a]] -= dp[a]


@njit(cache=True, error_model="numpy")
def rolling_step(state, consts, zeta_idx, theta_new, projection_iterations):
    """The estimated object poses after the joints move from the angles in
    `state` (whose object coordinates hold the current estimate p_B) to
    theta_new: the midpoint rule on dp_B/dtheta = B L^+ J_F (`object_rates`),
    second order in the increment, then `projection_iterations` steps of
    `project_contacts` (0: none). Returns the new p_B (3m)."""
    c = GraspConsts(*consts)
    fq, obj_q = c.fq, c.obj_q
    d = theta_new - state[fq]
    k1 = object_rates(state, consts, zeta_idx, d)
    mid = state.copy()
    for a in range(fq.size):
        mid[fq[a]] += 0.5 * d[a]
    for a in range(obj_q.size):
        mid[obj_q[a]] += 0.5 * k1[a]
    k2 = object_rates(mid, consts, zeta_idx, d)
    new = state.copy()
    for a in range(fq.size):
        new[fq[a]] = theta_new[a]
    for a in range(obj_q.size):
        new[obj_q[a]] += k2[a]
    if projection_iterations > 0:
        project_contacts(new, consts, projection_iterations)
    return new[obj_q].copy()
