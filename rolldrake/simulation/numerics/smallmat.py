"""Dense linear algebra on the small matrices of the control loop (at most a
few dozen rows), compiled with numba. Plain loops: numba's `@` and
`np.linalg` need SciPy's BLAS/LAPACK, and at these sizes loops are faster
than a call into either."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def matmul(A, B):
    """A @ B for 2-D arrays."""
    n, k = A.shape
    m = B.shape[1]
    C = np.zeros((n, m))
    for i in range(n):
        for p in range(k):
            a = A[i, p]
            if a != 0.0:
                for j in range(m):
                    C[i, j] += a * B[p, j]
    return C


@njit(cache=True, error_model="numpy")
def tmatmul(A, B):
    """A.T @ B for 2-D arrays."""
    k, n = A.shape
    m = B.shape[1]
    C = np.zeros((n, m))
    for p in range(k):
        for i in range(n):
            a = A[p, i]
            if a != 0.0:
                for j in range(m):
                    C[i, j] += a * B[p, j]
    return C


@njit(cache=True, error_model="numpy")
def matvec(A, x):
    """A @ x."""
    n, k = A.shape
    y = np.zeros(n)
    for i in range(n):
        s = 0.0
        for p in range(k):
            s += A[i, p] * x[p]
        y[i] = s
    return y


@njit(cache=True, error_model="numpy")
def tmatvec(A, x):
    """A.T @ x."""
    k, n = A.shape
    y = np.zeros(n)
    for p in range(k):
        xp = x[p]
        for i in range(n):
            y[i] += A[p, i] * xp
    return y


@njit(cache=True, error_model="numpy")
def solve(A, B):
    """X with A X = B (A square, B 2-D): Gaussian elimination with partial
    pivoting. A singular A gives non-finite X, which the callers' divergence
    checks report."""
    n = A.shape[0]
    m = B.shape[1]
    LU = A.copy()
    X = B.copy()
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(LU[r, c]) > abs(LU[p, c]):
                p = r
        if p != c:
            for j in range(n):
                LU[c, j], LU[p, j] = LU[p, j], LU[c, j]
            for j in range(m):
                X[c, j], X[p, j] = X[p, j], X[c, j]
        d = LU[c, c]
        for r in range(c + 1, n):
            f = LU[r, c] / d
            if f != 0.0:
                for j in range(c, n):
                    LU[r, j] -= f * LU[c, j]
                for j in range(m):
                    X[r, j] -= f * X[c, j]
    for c in range(n - 1, -1, -1):
        d = LU[c, c]
        for j in range(m):
            s = X[c, j]
            for k in range(c + 1, n):
                s -= LU[c, k] * X[k, j]
            X[c, j] = s / d
    return X


#: Relative damping of W W^T in `row_solve`: far below round-off effects on a
#: full-rank W, and it keeps W^+ finite when W loses rank (a grasp whose
#: Condition 1 fails, simulated with --force).
PINV_DAMPING = 1e-12


@njit(cache=True, error_model="numpy")
def row_solve(W, B):
    """(W W^T + eps I)^-1 B with eps = PINV_DAMPING * trace(W W^T) / rows:
    W^T row_solve(W, b) is the pseudo-inverse W^+ b for W of full row rank,
    and its damped (finite) limit when W is rank deficient."""
    G = matmul(W, W.T.copy())
    r = G.shape[0]
    tr = 0.0
    for i in range(r):
        tr += G[i, i]
    eps = PINV_DAMPING * tr / max(r, 1)
    for i in range(r):
        G[i, i] += eps
    return solve(G, B)


@njit(cache=True, error_model="numpy")
def null_space(W):
    """Orthonormal basis (columns) of Ker W: modified Gram-Schmidt with
    column pivoting on the projector P = I - W^T (W W^T + eps I)^-1 W
    (`row_solve`), keeping directions while their norm in P exceeds 1e-6.
    For W of full row rank that is n - rows columns; a rank-deficient W (a
    grasp failing Condition 1, run with --force) keeps its larger kernel."""
    r, n = W.shape
    P = -tmatmul(W, row_solve(W, W))
    for i in range(n):
        P[i, i] += 1.0
    N = np.zeros((n, n))
    k = 0
    while k < n:
        best, jb = -1.0, 0
        for j in range(n):
            s = 0.0
            for i in range(n):
                s += P[i, j] * P[i, j]
            if s > best:
                best, jb = s, j
        if best < 1e-12:
            break
        nrm = np.sqrt(best)
        for i in range(n):
            N[i, k] = P[i, jb] / nrm
        for j in range(n):  # remove the new direction from every column
            d = 0.0
            for i in range(n):
                d += N[i, k] * P[i, j]
            for i in range(n):
                P[i, j] -= d * N[i, k]
        k += 1
    return N[:, :k].copy()
