"""Rank decisions by SVD with one tolerance relative to the matrix scale."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A singular value counts when sigma > RANK_RTOL * sigma_max (docs/decisions/rank-tolerance.md).
RANK_RTOL = 1e-9


@dataclass(frozen=True)
class Rank:
    """rank, and the singular values that decided it.

    sigma_kept: smallest singular value counted in the rank (None for rank 0);
    sigma_dropped: largest singular value below the tolerance (None if full).
    A sigma_kept close to the tolerance means a near-singular configuration.
    """

    rank: int
    sigma_kept: float | None
    sigma_dropped: float | None
    tol: float


def numerical_rank(M: np.ndarray) -> Rank:
    """rank M = #{sigma_i > RANK_RTOL * sigma_max}."""
    if M.size == 0:
        return Rank(0, None, None, 0.0)
    s = np.linalg.svd(M, compute_uv=False)
    tol = RANK_RTOL * s[0] if s[0] > 0 else 0.0
    rank = int(np.sum(s > tol)) if s[0] > 0 else 0
    return Rank(
        rank=rank,
        sigma_kept=float(s[rank - 1]) if rank > 0 else None,
        sigma_dropped=float(s[rank]) if rank < len(s) else None,
        tol=float(tol),
    )


def null_space(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of Ker M, with the same tolerance."""
    if M.shape[0] == 0:
        return np.eye(M.shape[1])
    _, s, Vt = np.linalg.svd(M)
    tol = RANK_RTOL * s[0] if s.size and s[0] > 0 else 0.0
    rank = int(np.sum(s > tol)) if s.size and s[0] > 0 else 0
    return Vt[rank:].T.copy()


def rank_and_null_space(M: np.ndarray) -> tuple[Rank, np.ndarray]:
    """numerical_rank(M) and null_space(M) from one SVD."""
    if M.shape[0] == 0:
        return Rank(0, None, None, 0.0), np.eye(M.shape[1])
    _, s, Vt = np.linalg.svd(M)
    tol = RANK_RTOL * s[0] if s.size and s[0] > 0 else 0.0
    rank = int(np.sum(s > tol)) if s.size and s[0] > 0 else 0
    r = Rank(
        rank=rank,
        sigma_kept=float(s[rank - 1]) if rank > 0 else None,
        sigma_dropped=float(s[rank]) if rank < len(s) else None,
        tol=float(tol),
    )
    return r, Vt[rank:].T.copy()


#: `rank_and_null_space_qr` trusts a QR when every |R_ii| exceeds this fraction of the largest.
QR_TRUST_RTOL = 1e-6


def rank_and_null_space_qr(M: np.ndarray) -> tuple[Rank, np.ndarray]:
    """Like rank_and_null_space for a wide M of full row rank, from a QR of M^T
    (an order of magnitude cheaper than the SVD with V): M^T = Q [R; 0] and
    Ker M = span Q[:, rows:]. Full row rank is trusted only when every |R_ii| >
    QR_TRUST_RTOL max |R_ii| (a rank-deficient M has a singular R); otherwise,
    or for a tall M, the SVD decides. sigma_kept is then min |R_ii|, an
    estimate of the smallest singular value."""
    rows, cols = M.shape
    if rows == 0 or rows > cols:
        return rank_and_null_space(M)
    Q, R = np.linalg.qr(M.T, mode="complete")
    d = np.abs(np.diag(R))
    if d.min() <= QR_TRUST_RTOL * d.max():
        return rank_and_null_space(M)
    return Rank(rank=rows, sigma_kept=float(d.min()), sigma_dropped=None, tol=float(RANK_RTOL * d.max())), Q[
        :, rows:
    ].copy()


def numerical_ranks(*matrices: np.ndarray) -> list[Rank]:
    """numerical_rank of several matrices with one batched SVD (zero padding
    adds only zero singular values, which are ignored)."""
    if any(M.size == 0 for M in matrices):
        return [numerical_rank(M) for M in matrices]
    R = max(M.shape[0] for M in matrices)
    C = max(M.shape[1] for M in matrices)
    stack = np.zeros((len(matrices), R, C))
    for k, M in enumerate(matrices):
        stack[k, : M.shape[0], : M.shape[1]] = M
    S = np.linalg.svd(stack, compute_uv=False)
    out = []
    for k, M in enumerate(matrices):
        s = S[k, : min(M.shape)]
        tol = RANK_RTOL * s[0] if s[0] > 0 else 0.0
        rank = int(np.count_nonzero(s > tol)) if s[0] > 0 else 0
        out.append(
            Rank(
                rank=rank,
                sigma_kept=float(s[rank - 1]) if rank > 0 else None,
                sigma_dropped=float(s[rank]) if rank < len(s) else None,
                tol=float(tol),
            )
        )
    return out
