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
    """`simplex_basis` without the basis."""
    basis = np.empty(A.shape[0], dtype=np.int64)
    return simplex_basis(A, b, c, phase2, x, feas_rtol, basis)


@njit(cache=True)
def simplex_basis(A, b, c, phase2, x, feas_rtol, basis):
    """min c.x s.t. A x = b, x >= 0 (two phases, Bland's rule), feasible when
    the artificials sum to at most feas_rtol (1 + |b|_1); the solution is
    written to x (len >= A.shape[1]; untouched unless phase2 is optimal).
    Returns (status, value): 0 optimal, 1 infeasible, 2 unbounded, 3 not finished;
    the final basis is left in `basis` (column indices, >= A.shape[1] for artificials)."""
    m, n = A.shape
    T = np.zeros((m + 1, n + m + 1))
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
def _phase1_rows(rows, nv, w_min):
    """The rows of the friction margin's phase-1 program that do not depend on kappa
    (y scaled by 1 / w_min): per contact y_2c + y_2c+1 - s_c = 1, per edge y + u = 1 / w_min."""
    nc = nv // 2
    top = 1.0 / w_min
    nr, ncol = rows + nc + nv, nv + nc + nv  # y, normal slacks, upper slacks
    A = np.zeros((nr, ncol))
    b = np.zeros(nr)
    for k in range(nc):
        b[rows + k] = 1.0
        A[rows + k, 2 * k] = 1.0
        A[rows + k, 2 * k + 1] = 1.0
        A[rows + k, nv + k] = -1.0
    for j in range(nv):
        b[rows + nc + j] = top
        A[rows + nc + j, j] = 1.0
        A[rows + nc + j, nv + nc + j] = 1.0
    return A, b


@njit(cache=True)
def _phase1(A, b, Dn, Dt, kappa):
    """Whether kappa is feasible (D(kappa) y = 0 in the rows of `_phase1_rows`), or 3: not finished."""
    rows, nv = Dn.shape
    for i in range(rows):
        for j in range(nv):
            A[i, j] = Dn[i, j] + kappa * Dt[i, j]
    zero_c = np.zeros(A.shape[1])
    st, _ = simplex(A, b, zero_c, False, zero_c, FRAC_FEAS_RTOL)
    return st


@njit(cache=True)
def _edge_parts(D):
    """D_n, D_t of D = D_B^T V: each contact's two edge columns split into their
    normal part (the mean) and their friction part (+- half the difference)."""
    rows, nv = D.shape
    Dn = np.zeros((rows, nv))
    Dt = np.zeros((rows, nv))
    for i in range(rows):
        for k in range(nv // 2):
            g = 0.5 * (D[i, 2 * k] + D[i, 2 * k + 1])
            h = 0.5 * (D[i, 2 * k] - D[i, 2 * k + 1])
            Dn[i, 2 * k] = Dn[i, 2 * k + 1] = g
            Dt[i, 2 * k] = h
            Dt[i, 2 * k + 1] = -h
    return Dn, Dt


@njit(cache=True)
def friction_cells(D, Y, w_min):
    """The reference of `kappa_cells` (the batch's margin before it was exact), and its
    fallback: kappa* per planar cell, bisected with the phase-1 programs of `_phase1_rows`
    (the rule of `forces.friction_margin`: some 0 <= y <= 1 with D(kappa) y = 0, D(kappa)
    = D_n + kappa D_t, and every normal force y_2c + y_2c+1 >= w_min) from kappa = 0
    and the bracket [0, kappa_0], kappa_0 the largest ratio |y_2c - y_2c+1| / (y_2c +
    y_2c+1) of the squeeze witness Y (checked first). Returns (kappa, ok): the bracket's
    feasible end (1 if none; to kappa_0 2**-FRAC_STEPS), ok False if a program did not finish."""
    N, rows, nv = D.shape
    nc = nv // 2
    A, b = _phase1_rows(rows, nv, w_min)
    out = np.ones(N)
    ok = np.ones(N, dtype=np.bool_)
    for cell in range(N):
        k0 = 0.0
        for k in range(nc):
            a0, a1 = Y[cell, 2 * k], Y[cell, 2 * k + 1]
            k0 = max(k0, abs(a0 - a1) / (a0 + a1))
        Dn, Dt = _edge_parts(D[cell])
        lo, hi = 0.0, 1.0
        for step in range(FRAC_STEPS + 2):
            kappa = 0.0 if step == 0 else (k0 if step == 1 else 0.5 * (lo + hi))
            st = _phase1(A, b, Dn, Dt, kappa)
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


#: the exact friction margin (`kappa_star`): Dinkelbach steps at most, and the stop:
#: the step's program value F >= -KAPPA_STOP (F in units of the friction ratio)
KAPPA_ITER = 60
KAPPA_STOP = 1e-12
#: ... or the last step shrank kappa by less than this (relative)
KAPPA_STEP = 1e-9
#: the steps' weights (denominators of the last iterate) are kept above this: smaller ones
#: (normal forces near w_min) leave the dense tableau without its accuracy
KAPPA_WEIGHT_FLOOR = 1e-3


@njit(cache=True)
def _refine(A, b, c, basis, x, val):
    """The basic solution of the final basis solved anew from A and b (Gaussian
    elimination with partial pivoting over the basic columns; rows left to artificials
    are redundant), which the tableau's accumulated round-off otherwise spoils; returns
    c.x (x and val as they were if the basis is singular)."""
    m, n = A.shape
    k = 0
    for j in basis:
        if j < n:
            k += 1
    cols = np.empty(k, dtype=np.int64)
    M = np.empty((m, k + 1))
    q = 0
    for j in basis:
        if j < n:
            cols[q] = j
            M[:, q] = A[:, j]
            q += 1
    M[:, k] = b
    used = np.zeros(m, dtype=np.bool_)
    prow = np.empty(k, dtype=np.int64)
    for q in range(k):
        r, best = -1, 0.0
        for i in range(m):
            if not used[i] and abs(M[i, q]) > best:
                r, best = i, abs(M[i, q])
        if r < 0:
            return val  # singular: keep the tableau's solution
        used[r] = True
        prow[q] = r
        for i in range(m):
            if i != r and M[i, q] != 0.0:
                f = M[i, q] / M[r, q]
                M[i, q:] -= f * M[r, q:]
    x[:n] = 0.0
    val = 0.0
    for q in range(k):
        r = prow[q]
        v = M[r, k] / M[r, q]
        x[cols[q]] = v
        val += c[cols[q]] * v
    return val


@njit(cache=True)
def _is_force(G, H, w_min, x):
    """Whether the program's (f, g) is what it claims: w_min <= f <= 2 and G f + H g = 0
    (to 1e-9 of the terms' size)."""
    rows, nc = G.shape
    for k in range(nc):
        if x[k] < -1e-9 or x[k] > 2.0 - w_min + 1e-9:
            return False
    for i in range(rows):
        acc = 0.0
        size = 0.0
        for k in range(nc):
            fk = w_min + x[k]
            gk = x[nc + k] - x[2 * nc + k]
            acc += G[i, k] * fk + H[i, k] * gk
            size += abs(G[i, k] * fk) + abs(H[i, k]) * (x[nc + k] + x[2 * nc + k])
        if abs(acc) > 1e-9 * (size + w_min):
            return False
    return True


@njit(cache=True)
def _fraction_program(G, H, w_min, kappa, weight, A, b, c):
    """A Dinkelbach program: F = min t over (f, g) with G f + H g = 0 (a pure internal
    force, eq. 13: f_c the normal force of contact c, g_c its friction force in units of
    mu), w_min <= f_c <= 2 and, per contact, the pieces |g_c| - kappa f_c <= t d_c and
    |g_c| - kappa (2 - f_c) <= t e_c with weights weight = (d, e) (the denominators at
    the last iterate). Written for `simplex` (x >= 0) with f = w_min + p, g = g+ - g-
    (|g| as g+ + g-), t = t' - shift and a slack per inequality: columns p, g+, g-, the
    slacks of f <= 2, the 2 slacks of the pieces, t'. Returns shift."""
    rows, nc = G.shape
    A[:, :] = 0.0
    big = 0.0
    for q in range(2 * nc):
        big = max(big, weight[q])
    shift = 2.0 * kappa / big + 1.0  # t >= (|g| - kappa D_i) / weight_i >= -2 kappa / max(weight)
    tcol = 6 * nc
    for i in range(rows):
        acc = 0.0
        for k in range(nc):
            A[i, k] = G[i, k]
            A[i, nc + k] = H[i, k]
            A[i, 2 * nc + k] = -H[i, k]
            acc += G[i, k]
        b[i] = -w_min * acc
    for k in range(nc):
        r = rows + k
        A[r, k] = 1.0
        A[r, 3 * nc + k] = 1.0
        b[r] = 2.0 - w_min
        for q in range(2):  # g+ + g- >= |g| stands for both signs of g
            r = rows + nc + 2 * k + q
            wq = weight[k] if q == 0 else weight[nc + k]
            A[r, nc + k] = 1.0
            A[r, 2 * nc + k] = 1.0
            A[r, 4 * nc + 2 * k + q] = 1.0
            A[r, tcol] = -wq
            if q == 0:  # |g| - kappa f <= t d
                A[r, k] = -kappa
                b[r] = kappa * w_min - wq * shift
            else:  # |g| - kappa (2 - f) <= t e
                A[r, k] = kappa
                b[r] = kappa * (2.0 - w_min) - wq * shift
    c[:] = 0.0
    c[tcol] = 1.0
    return shift


@njit(cache=True)
def kappa_star(G, H, w_min):
    """kappa* of one planar grasp exactly, for the rule of `friction_cells`. With f = y_a +
    y_b and g = kappa (y_a - y_b) the edges' bilinear terms become linear: kappa is
    feasible iff some (f, g) with G f + H g = 0, w_min <= f <= 2 has |g_c| <= kappa h_c,
    h_c = min(f_c, 2 - f_c) (y in [0, 1]); kappa* = min over that polytope of max_c
    |g_c| / h_c, a generalized linear-fractional program. Dinkelbach-type iteration
    (Crouzeix, Ferland, Schaible): from a force x_k of ratio kappa_k, minimize max_i
    (N_i - kappa_k D_i) / D_i(x_k) (numerators +-g_c, denominators f_c, 2 - f_c); the
    optimum has ratio kappa_k+1 <= kappa_k, and kappa_k = kappa* when its value is 0.
    The weights D_i(x_k) make the steps superlinear (with weights 1 they crawl where a
    normal force nears w_min). kappa = 0 first, then steps from kappa = 1 (weights 1).
    G, H (rows, nc): D_B^T of each contact's normal and friction part. Returns (kappa, y,
    status): 0 found (y the multipliers of the edges n +- kappa mu t), 1 no force even at
    kappa = 1, 3 a program did not finish or lost its accuracy."""
    rows, nc = G.shape
    nr, ncol = rows + 3 * nc, 6 * nc + 1
    A = np.zeros((nr, ncol))
    b = np.zeros(nr)
    c = np.zeros(ncol)
    x = np.zeros(ncol)
    f = np.zeros(nc)
    g = np.zeros(nc)
    y = np.zeros(2 * nc)
    weight = np.ones(2 * nc)
    basis = np.empty(nr, dtype=np.int64)
    kappa = 0.0
    found = False
    for it in range(KAPPA_ITER + 2):
        shift = _fraction_program(G, H, w_min, kappa, weight, A, b, c)
        st, val = simplex_basis(A, b, c, True, x, FEAS_RTOL, basis)
        if st == 0:
            val = _refine(A, b, c, basis, x, val)
        if st == 0 and not _is_force(G, H, w_min, x):
            st = 3  # the tableau lost its accuracy
        if st != 0:
            if found:
                break  # kappa is attained by f, g; later steps only refine it
            return 1.0, y, (1 if st == 1 and it == 0 else 3)
        F = val - shift
        if found and F >= -KAPPA_STOP:
            break  # kappa is kappa*: f, g hold its force
        if it == 0 and F <= KAPPA_STOP:
            for k in range(nc):  # a frictionless squeeze: f from this program, g = 0
                f[k] = w_min + x[k]
                g[k] = 0.0
            kappa, found = 0.0, True
            break
        if it == 0:
            kappa = 1.0  # F(1) decides whether any kappa <= 1 is feasible, and starts the steps
            continue
        if not found and F > KAPPA_STOP:
            return 1.0, y, 1  # kappa = 1 is not feasible either
        ratio = 0.0
        for k in range(nc):
            fk = w_min + x[k]
            gk = x[nc + k] - x[2 * nc + k]
            h = min(fk, 2.0 - fk)
            if abs(gk) > 0.0:
                ratio = max(ratio, abs(gk) / h if h > 0.0 else np.inf)
        if found and ratio >= kappa:
            break  # no progress (round-off): kappa and its force stand
        for k in range(nc):
            f[k] = w_min + x[k]
            g[k] = x[nc + k] - x[2 * nc + k]
            weight[k] = max(f[k], KAPPA_WEIGHT_FLOOR)
            weight[nc + k] = max(2.0 - f[k], KAPPA_WEIGHT_FLOOR)
        step = kappa - ratio
        kappa, found = ratio, True
        if step <= KAPPA_STEP * max(kappa, 1e-3):
            break  # converged (superlinearly: the next step would be far smaller)
    for k in range(nc):
        d = g[k] / kappa if kappa > 0.0 else 0.0
        y[2 * k] = min(max(0.5 * (f[k] + d), 0.0), 1.0)
        y[2 * k + 1] = min(max(0.5 * (f[k] - d), 0.0), 1.0)
    return kappa, y, 0


#: `kappa_certified`: kappa* - KAPPA_CERTIFY (1 + kappa*) must be infeasible
KAPPA_CERTIFY = 1e-6


@njit(cache=True)
def kappa_certified(D, w_min):
    """`kappa_star` of D = D_B^T V (rows, 2 nc), checked: the phase-1 program of
    `friction_cells` (the bisection's own feasibility rule) must find kappa* -
    KAPPA_CERTIFY (1 + kappa*) infeasible. Returns (kappa, y, status): status as
    `kappa_star`, and 2 where the check fails (a step of the iteration stopped early:
    the caller bisects instead)."""
    Dn, Dt = _edge_parts(D)
    kappa, y, st = kappa_star(np.ascontiguousarray(Dn[:, 0::2]), np.ascontiguousarray(Dt[:, 0::2]), w_min)
    if st != 0 or kappa == 0.0:
        return kappa, y, st
    below = kappa - KAPPA_CERTIFY * (1.0 + kappa)
    if below <= 0.0:
        below = 0.0
    A, b = _phase1_rows(D.shape[0], D.shape[1], w_min)
    ph = _phase1(A, b, Dn, Dt, below)
    if ph == 1:
        return kappa, y, 0
    return kappa, y, 2


@njit(cache=True)
def kappa_cells(D, w_min):
    """`kappa_certified` per cell of D = D_B^T V (N, rows, 2 nc). Returns (kappa, status)
    per cell: kappa 1 where no force fits the full cones (status 1); status 2 or 3: the
    caller bisects those cells (`friction_cells`)."""
    N = D.shape[0]
    out = np.ones(N)
    status = np.zeros(N, dtype=np.int64)
    for cell in range(N):
        k, _, st = kappa_certified(D[cell], w_min)
        out[cell] = k
        status[cell] = st
    return out, status
