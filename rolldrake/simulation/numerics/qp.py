"""The squeeze QP compiled with numba: a dense solver for small strictly convex
QPs (Goldfarb-Idnani dual active set) and the controller's whole internal-force
step (eq. 25's k_B) as one call.

    min 1/2 x^T H x + g^T x   s.t.   A x >= b,   H symmetric positive definite

Goldfarb and Idnani (1983), "A numerically stable dual method for solving
strictly convex quadratic programs", as in quadprog: start at the
unconstrained minimum -H^-1 g, add the most violated constraint, and take
steps that keep the iterate optimal for the active set with dual
multipliers >= 0, dropping a constraint whose multiplier reaches zero. It
keeps J = L^-T Q (H = L L^T) and the upper triangular R with J^T N = [R; 0]
(N the active normals) up to date by Givens rotations. The answer is exact
on termination (no iteration tolerance), or the problem is infeasible.
Rows are scaled to unit norm inside, so the tolerances below are in units
of x.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rolldrake.simulation.numerics.data import GraspGeometry, Squeeze
from rolldrake.simulation.numerics.kernels import contact_components, qp_constraints
from rolldrake.simulation.numerics.smallmat import matvec, tmatvec

#: solve_qp's status: the optimum was found
OPTIMAL = 0
#: no x satisfies A x >= b
INFEASIBLE = 1
#: the iteration cap was reached (a cycle through degenerate active sets)
ITERATION_LIMIT = 2
#: H is not (numerically) positive definite, or the data is not finite
NOT_CONVEX = 3

#: a (unit) constraint normal whose part outside the span of the active normals
#: (in the H^-1 metric) is below DEPENDENT times its length is taken as dependent
DEPENDENT = 1e-10
#: a (unit) row counts as violated when a_j x - b_j < -FEAS_TOL (1 + |b_j| + |x|)
FEAS_TOL = 1e-12
#: a row of norm <= ZERO_ROW * max row norm is a zero row: satisfied iff b_j <= FEAS_TOL (1 + max |b|)
ZERO_ROW = 1e-13


@njit(cache=True, error_model="numpy")
def _inverse_cholesky(H):
    """(L^-T, True) for H = L L^T, or (_, False) when a pivot is not positive."""
    n = H.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not (s > 0.0 and s > 1e-14 * H[j, j]):  # also catches NaN
            return L, False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    J = np.zeros((n, n))  # J = L^-T: upper triangular, column c of L^-1 is row c of J
    for c in range(n):
        J[c, c] = 1.0 / L[c, c]
        for i in range(c + 1, n):
            s = 0.0
            for k in range(c, i):
                s -= L[i, k] * J[c, k]
            J[c, i] = s / L[i, i]
    return J, True


@njit(cache=True, error_model="numpy")
def _rotate_columns(J, a, b, c, s):
    """Columns (a, b) of J <- (c J_a + s J_b, -s J_a + c J_b)."""
    for k in range(J.shape[0]):
        ja, jb = J[k, a], J[k, b]
        J[k, a] = c * ja + s * jb
        J[k, b] = -s * ja + c * jb


@njit(cache=True, error_model="numpy")
def solve_qp_dual(H, g, A, b, max_iter=0):
    """min 1/2 x^T H x + g^T x s.t. A x >= b (H n x n SPD, A m x n).

    Returns (x, lam, status, iterations): lam >= 0 the multipliers of the
    rows (H x + g = A^T lam, lam_j (A x - b)_j = 0 at the optimum); status
    OPTIMAL, INFEASIBLE, ITERATION_LIMIT or NOT_CONVEX (x is then the last
    iterate, or zero). max_iter <= 0 means 10 (m + n) + 10 steps."""
    n, m = g.size, b.size
    x, lam = np.zeros(n), np.zeros(m)
    for i in range(n):
        if not np.isfinite(g[i]):
            return x, lam, NOT_CONVEX, 0
        for j in range(n):
            if not np.isfinite(H[i, j]):
                return x, lam, NOT_CONVEX, 0
    J, ok = _inverse_cholesky(H)
    if not ok:
        return x, lam, NOT_CONVEX, 0
    x = -matvec(J, tmatvec(J, g))  # the unconstrained minimum -H^-1 g, H^-1 = J J^T
    # unit rows; zero rows decided at once
    nrm = np.empty(m)
    big, bmax = 0.0, 0.0
    for j in range(m):
        s = 0.0
        for i in range(n):
            s += A[j, i] * A[j, i]
        nrm[j] = np.sqrt(s)
        if not (np.isfinite(nrm[j]) and np.isfinite(b[j])):
            return x, lam, NOT_CONVEX, 0
        big = max(big, nrm[j])
        bmax = max(bmax, abs(b[j]))
    An, bn = np.empty((m, n)), np.empty(m)
    skip = np.zeros(m, np.bool_)  # zero rows and the active set
    for j in range(m):
        if nrm[j] <= ZERO_ROW * big or nrm[j] == 0.0:
            skip[j] = True
            if b[j] > FEAS_TOL * (1.0 + bmax):
                return x, lam, INFEASIBLE, 0
            nrm[j] = 1.0
            continue
        for i in range(n):
            An[j, i] = A[j, i] / nrm[j]
        bn[j] = b[j] / nrm[j]
    if max_iter <= 0:
        max_iter = 10 * (m + n) + 10
    act = np.empty(n, np.int64)  # the active rows, in R's column order
    u = np.zeros(n)  # their multipliers (of the unit rows)
    R = np.zeros((n, n))
    d, z, r = np.empty(n), np.empty(n), np.empty(n)
    q, it = 0, 0
    while True:
        # step 1: the most violated row, or done
        xn = 0.0
        for i in range(n):
            xn += x[i] * x[i]
        xn = np.sqrt(xn)
        p, worst = -1, 0.0
        for j in range(m):
            if skip[j]:
                continue
            s = -bn[j]
            for i in range(n):
                s += An[j, i] * x[i]
            if s < -FEAS_TOL * (1.0 + abs(bn[j]) + xn) and s < worst:
                p, worst = j, s
        if p < 0:
            break
        up = 0.0  # the multiplier of row p
        while True:  # step 2: steps towards satisfying row p
            it += 1
            if it > max_iter:
                return x, lam, ITERATION_LIMIT, it
            for i in range(n):  # d = J^T n_p
                s = 0.0
                for k in range(n):
                    s += J[k, i] * An[p, k]
                d[i] = s
            dd, d2 = 0.0, 0.0
            for i in range(n):
                dd += d[i] * d[i]
                if i >= q:
                    d2 += d[i] * d[i]
            full = d2 > DEPENDENT * DEPENDENT * dd  # n_p is independent of the active normals
            for k in range(n):  # z = J_2 d_2: the primal step direction
                s = 0.0
                if full:
                    for i in range(q, n):
                        s += J[k, i] * d[i]
                z[k] = s
            for i in range(q - 1, -1, -1):  # r = R^-1 d_1: minus the dual step direction
                s = d[i]
                for k in range(i + 1, q):
                    s -= R[i, k] * r[k]
                r[i] = s / R[i, i]
            t1, l = np.inf, -1  # the partial (dual) step: the first active multiplier to reach zero
            for i in range(q):
                if r[i] > 0.0 and max(u[i], 0.0) / r[i] < t1:
                    t1, l = max(u[i], 0.0) / r[i], i
            t2 = np.inf  # the full step: row p becomes active (z^T n_p = |d_2|^2)
            if full:
                s = -bn[p]
                for i in range(n):
                    s += An[p, i] * x[i]
                t2 = -s / d2
            if not full and l < 0:
                return x, lam, INFEASIBLE, it
            t = min(t1, t2)
            if full:
                for i in range(n):
                    x[i] += t * z[i]
            for i in range(q):
                u[i] -= t * r[i]
            up += t
            if full and t2 <= t1:  # add row p: rotate d_2 onto d[q], d[:q + 1] becomes R's new column
                for i in range(n - 1, q, -1):
                    if d[i] != 0.0:
                        h = np.hypot(d[i - 1], d[i])
                        c, s = d[i - 1] / h, d[i] / h
                        d[i - 1], d[i] = h, 0.0
                        _rotate_columns(J, i - 1, i, c, s)
                for i in range(q + 1):
                    R[i, q] = d[i]
                act[q], u[q] = p, up
                skip[p] = True
                q += 1
                break
            # drop active row l (its multiplier is zero), restore R's triangle
            skip[act[l]] = False
            for k in range(l, q - 1):
                act[k], u[k] = act[k + 1], u[k + 1]
                for i in range(k + 2):
                    R[i, k] = R[i, k + 1]
            for i in range(n):
                R[i, q - 1] = 0.0
            q -= 1
            for k in range(l, q):
                a_, b_ = R[k, k], R[k + 1, k]
                if b_ != 0.0:
                    h = np.hypot(a_, b_)
                    c, s = a_ / h, b_ / h
                    for col in range(k, q):
                        r0, r1 = R[k, col], R[k + 1, col]
                        R[k, col], R[k + 1, col] = c * r0 + s * r1, -s * r0 + c * r1
                    R[k + 1, k] = 0.0
                    _rotate_columns(J, k, k + 1, c, s)
            for col in range(n):
                R[q, col] = 0.0
    for i in range(q):
        lam[act[i]] = max(u[i], 0.0) / nrm[act[i]]
    return x, lam, OPTIMAL, it


@njit(cache=True, error_model="numpy")
def solve_qp(H, g, A, b):
    """(x, status) of min 1/2 x^T H x + g^T x s.t. A x >= b: `solve_qp_dual`
    without the multipliers."""
    x, _, status, _ = solve_qp_dual(H, g, A, b, 0)
    return x, status


@njit(cache=True, error_model="numpy")
def squeeze_qp(dyn, consts, geom, desired, gains, squeeze):
    """The internal-force command of eq. 25 in one call: f_CB = f_0 + N_B k_B
    (f_0 = W^+ F, eq. 26; N_B a basis of Ker W) with k_B minimizing
    |k_B|^2 + w_t |T k_B + t|^2 (T k_B + t the tangential components of every
    finger and eq. 11 object contact force, w_t = squeeze.tangential_weight)
    subject to the normal and friction-cone rows of `kernels.qp_constraints`.
    Returns the (normal, tangential) components of N_B k_B per finger contact
    and the status of `solve_qp` (OPTIMAL or not). With Ker W = {0}: zero,
    feasible iff f_0 alone meets the rows (to 1e-9)."""
    rows, lows, N, _, T, t = qp_constraints(dyn, consts, geom, desired, gains, squeeze)
    u, w_t = GraspGeometry(*geom).u, Squeeze(*squeeze).tangential_weight
    n_k = N.shape[1]
    if n_k == 0:
        for i in range(lows.size):
            if lows[i] > 1e-9:
                return np.zeros(2 * u.shape[0]), INFEASIBLE
        return np.zeros(2 * u.shape[0]), OPTIMAL
    H, g = np.zeros((n_k, n_k)), np.zeros(n_k)  # 2 (I + w_t T^T T), 2 w_t T^T t
    for a in range(n_k):
        H[a, a] = 2.0
    for s in range(T.shape[0]):
        for a in range(n_k):
            g[a] += 2.0 * w_t * T[s, a] * t[s]
            for c in range(n_k):
                H[a, c] += 2.0 * w_t * T[s, a] * T[s, c]
    k, status = solve_qp(H, g, rows, lows)
    return contact_components(matvec(N, k), u), status
