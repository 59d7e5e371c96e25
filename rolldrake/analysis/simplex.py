"""The dense simplex of the batched analysis (`batch.py`), compiled with
numba, and the small linear programs it solves cell by cell: Condition 3
(eq. 21) as `forces.condition_3` decides it, the squeeze margin and the
friction margin (`forces.Condition3Problem`). Two phases with Bland's rule
on a full tableau: a few microseconds per program, where one
`MathematicalProgram` solve costs about a millisecond.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: simplex tolerances: pivots and reduced costs; feasibility relative to |b|_1
PIVOT_TOL = 1e-11
FEAS_RTOL = 1e-9


@njit(cache=True)
def _pivot(T, basis, row, col):
    p = T[row, col]
    T[row, :] /= p
    for i in range(T.shape[0]):
        if i != row:
            f = T[i, col]
            if f != 0.0:
                T[i, :] -= f * T[row, :]
    basis[row] = col


@njit(cache=True)
def _iterate(T, basis, n_enter, max_iter):
    """Bland's rule on tableau T (last row: reduced costs, last column: rhs).
    Returns 0 optimal, 2 unbounded, 3 iteration limit."""
    m = T.shape[0] - 1
    rhs = T.shape[1] - 1
    for _ in range(max_iter):
        col = -1
        for j in range(n_enter):
            if T[m, j] < -PIVOT_TOL:
                col = j
                break
        if col < 0:
            return 0
        row = -1
        best = np.inf
        for i in range(m):
            a = T[i, col]
            if a > PIVOT_TOL:
                ratio = T[i, rhs] / a
                if ratio < best - 1e-14 or (abs(ratio - best) <= 1e-14 and basis[i] < basis[row]):
                    best = ratio
                    row = i
        if row < 0:
            return 2
        _pivot(T, basis, row, col)
    return 3


@njit(cache=True)
def simplex(A, b, c, phase2, x, feas_rtol=FEAS_RTOL):
    """min c.x s.t. A x = b, x >= 0 (two phases, Bland's rule), feasible when
    the artificials sum to at most feas_rtol (1 + |b|_1); the solution is
    written to x (len >= A.shape[1]; untouched unless phase2 is optimal).
    Returns (status, value): 0 optimal, 1 infeasible, 2 unbounded, 3 not finished."""
    m, n = A.shape
    T = np.zeros((m + 1, n + m + 1))
    basis = np.empty(m, dtype=np.int64)
    bnorm = 0.0
    for i in range(m):
        s = 1.0 if b[i] >= 0 else -1.0
        for j in range(n):
            T[i, j] = s * A[i, j]
        T[i, n + i] = 1.0
        T[i, n + m] = s * b[i]
        basis[i] = n + i
        bnorm += abs(b[i])
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += T[i, j]
        T[m, j] = -acc
    acc = 0.0
    for i in range(m):
        acc += T[i, n + m]
    T[m, n + m] = -acc
    max_iter = 50 * (m + n)
    st = _iterate(T, basis, n + m, max_iter)
    if st == 3:
        return 3, 0.0
    if -T[m, n + m] > feas_rtol * (1.0 + bnorm):
        return 1, 0.0
    if not phase2:
        return 0, 0.0
    # drive artificials out of the basis (their rows are redundant if no column is left)
    for i in range(m):
        if basis[i] >= n:
            for j in range(n):
                if abs(T[i, j]) > 1e-9:
                    _pivot(T, basis, i, j)
                    break
    for j in range(n + m + 1):
        T[m, j] = 0.0
    for j in range(n):
        T[m, j] = c[j]
    for i in range(m):
        cb = c[basis[i]] if basis[i] < n else 0.0
        if cb != 0.0:
            for j in range(n + m + 1):
                T[m, j] -= cb * T[i, j]
    # artificial columns may not enter again
    st = _iterate(T, basis, n, max_iter)
    if st != 0:
        return st, 0.0
    for j in range(n):
        x[j] = 0.0
    for i in range(m):
        if basis[i] < n:
            x[basis[i]] = T[i, n + m]
    return 0, -T[m, n + m]


@njit(cache=True)
def margin_cells(D):
    """Per cell, max t s.t. D y = 0, y >= t, mean(y) <= 1, t <= 1 with
    y = s + t (s >= 0): the squeeze program of forces.Condition3Problem
    (`interior_block`). Returns (t*, its y, ok)."""
    N, rows, nv = D.shape
    out = np.zeros(N)
    Y = np.zeros((N, nv))
    ok = np.ones(N, dtype=np.bool_)
    A = np.zeros((rows + 2, nv + 3))
    b = np.zeros(rows + 2)
    c = np.zeros(nv + 3)
    x = np.zeros(nv + 3)
    c[nv] = -1.0
    b[rows] = 1.0
    b[rows + 1] = 1.0
    for cell in range(N):
        A[:, :] = 0.0
        for i in range(rows):
            acc = 0.0
            for j in range(nv):
                A[i, j] = D[cell, i, j]
                acc += D[cell, i, j]
            A[i, nv] = acc
        for j in range(nv):
            A[rows, j] = 1.0 / nv
        A[rows, nv] = 1.0
        A[rows, nv + 1] = 1.0
        A[rows + 1, nv] = 1.0
        A[rows + 1, nv + 2] = 1.0
        st, val = simplex(A, b, c, True, x)
        if st == 0:
            out[cell] = -val
            for j in range(nv):
                Y[cell, j] = x[j] + x[nv]
        else:
            ok[cell] = False
    return out, Y, ok


#: the friction margin's bisection: steps after kappa = 0 (the bracket [0, kappa_0]
#: shrinks to kappa_0 / 2**FRAC_STEPS < 6.2e-5)
FRAC_STEPS = 14
#: its feasibility tolerance: where w* jumps at kappa* (seen on random shapes),
#: FEAS_RTOL accepted kappas 1e-4 below the jump
FRAC_FEAS_RTOL = 1e-12


@njit(cache=True)
def friction_cells(D, Y, w_min):
    """kappa* per cell for planar contacts (two cone columns per contact, edges
    n + mu t and n - mu t), as `forces.friction_margin` decides feasibility:
    the least kappa for which some 0 <= y <= 1 has D(kappa) y = 0 with every
    contact's normal force y_2c + y_2c+1 >= w_min, where D(kappa) = D_n +
    kappa D_t is D_B^T V with the friction parts of the cone edges scaled by
    kappa (`Condition3Problem.squeeze_block` with w* >= w_min): a pure
    internal force inside the cones of friction kappa mu. (Without the bound
    on y the programs near kappa* need multipliers 1e4 times others and the
    simplex misjudges them.) Feasibility grows with kappa, so kappa* is
    bisected with phase-1 programs, written with y scaled by 1 / w_min, from
    kappa = 0 and the bracket [0, kappa_0], kappa_0 < 1 the largest ratio
    |y_2c - y_2c+1| / (y_2c + y_2c+1) of Y, the squeeze program's witness
    (every y > 0; kappa_0 itself is checked first). Returns (kappa, ok): kappa
    the bracket's feasible end (1 when none is; kappa* to kappa_0 2**-FRAC_STEPS),
    ok False when a program did not finish."""
    N, rows, nv = D.shape
    nc = nv // 2
    top = 1.0 / w_min
    nr, ncol = rows + nc + nv, nv + nc + nv  # y, normal slacks, upper slacks
    A = np.zeros((nr, ncol))
    b = np.zeros(nr)
    zero_c = np.zeros(ncol)
    for k in range(nc):
        b[rows + k] = 1.0
        A[rows + k, 2 * k] = 1.0
        A[rows + k, 2 * k + 1] = 1.0
        A[rows + k, nv + k] = -1.0
    for j in range(nv):
        b[rows + nc + j] = top
        A[rows + nc + j, j] = 1.0
        A[rows + nc + j, nv + nc + j] = 1.0
    out = np.ones(N)
    ok = np.ones(N, dtype=np.bool_)
    Dn = np.zeros((rows, nv))
    Dt = np.zeros((rows, nv))
    for cell in range(N):
        k0 = 0.0
        for k in range(nc):
            a0, a1 = Y[cell, 2 * k], Y[cell, 2 * k + 1]
            k0 = max(k0, abs(a0 - a1) / (a0 + a1))
        for i in range(rows):
            for k in range(nc):
                g = 0.5 * (D[cell, i, 2 * k] + D[cell, i, 2 * k + 1])
                h = 0.5 * (D[cell, i, 2 * k] - D[cell, i, 2 * k + 1])
                Dn[i, 2 * k] = Dn[i, 2 * k + 1] = g
                Dt[i, 2 * k] = h
                Dt[i, 2 * k + 1] = -h
        lo, hi = 0.0, 1.0
        for step in range(FRAC_STEPS + 2):
            kappa = 0.0 if step == 0 else (k0 if step == 1 else 0.5 * (lo + hi))
            for i in range(rows):
                for j in range(nv):
                    A[i, j] = Dn[i, j] + kappa * Dt[i, j]
            st, _ = simplex(A, b, zero_c, False, zero_c, FRAC_FEAS_RTOL)
            if st == 3:
                ok[cell] = False
                break
            if st == 0:
                hi = kappa
                if step == 0:
                    break
            else:
                lo = kappa
                if step == 1:
                    hi = 1.0  # the witness' ratio misses w_min: bisect [kappa_0, 1]
        out[cell] = hi
    return out, ok


@njit(cache=True)
def condition_3_cells(D, W, n_finger_cols):
    """Condition 3 per cell from D = D_B^T V and W = M_B B (module docstring).
    Returns (verdict 0/1, ok) where ok is False when a program did not finish."""
    N, rows, nv = D.shape
    I_M = W.shape[2]
    out = np.zeros(N, dtype=np.int8)
    ok = np.ones(N, dtype=np.bool_)
    b = np.zeros(rows)
    zero_c = np.zeros(nv)
    for cell in range(N):
        A = D[cell]
        verdict = 1
        if n_finger_cols < nv:
            # recession: D d = 0, d_2 >= 0, d_1 >= 1, written with d_1 = 1 + u_1
            for i in range(rows):
                acc = 0.0
                for j in range(n_finger_cols, nv):
                    acc += A[i, j]
                b[i] = -acc
            st, _ = simplex(A, b, zero_c, False, zero_c)
            if st == 3:
                ok[cell] = False
                continue
            if st == 1:
                verdict = 0
        if verdict == 1:
            for sign in (1.0, -1.0):
                for k in range(I_M):
                    for i in range(rows):
                        b[i] = sign * W[cell, i, k]
                    st, _ = simplex(A, b, zero_c, False, zero_c)
                    if st == 3:
                        ok[cell] = False
                    if st != 0:
                        verdict = 0
                        break
                if verdict == 0:
                    break
        out[cell] = verdict
    return out, ok
