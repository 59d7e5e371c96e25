"""Object motion: I_M (eq. 4), the zeta selection (eq. 5), L and B (eq. 6),
Condition 1 (eq. 7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rolldrake.analysis.constraints import ConstraintMatrices
from rolldrake.analysis.grasp import Grasp, GraspError
from rolldrake.analysis.rank import RANK_RTOL, Rank, null_space, numerical_rank


@dataclass(frozen=True)
class Motion:
    """zeta-dot = E_L p_LF-dot + E_B p_B-dot with E_L = 0; p_B-dot = B zeta-dot,
    p_LF-dot = L zeta-dot (eq. 6)."""

    zeta: tuple[str, ...]
    E_B: np.ndarray  # I_M x k m selection of object velocity components
    B: np.ndarray  # k m x I_M
    L: np.ndarray  # c n x I_M
    rank_L: Rank

    @property
    def I_M(self) -> int:
        return self.B.shape[1]

    @property
    def E_L(self) -> np.ndarray:
        return np.zeros((self.E_B.shape[0], self.L.shape[0]))

    @property
    def condition_1(self) -> bool:
        """Ker L = {0}  <=>  rank L = I_M (eq. 7)."""
        return self.rank_L.rank == self.I_M


def coordinate_names(grasp: Grasp) -> list[str]:
    return [f"{o.name}.{c}" for o in grasp.objects for c in grasp.coords]


def selection_matrix(grasp: Grasp, zeta: tuple[str, ...]) -> np.ndarray:
    names = coordinate_names(grasp)
    E_B = np.zeros((len(zeta), len(names)))
    for row, z in enumerate(zeta):
        E_B[row, names.index(z)] = 1.0
    return E_B


def default_zeta(grasp: Grasp, D_O: np.ndarray, kernel: np.ndarray | None = None) -> tuple[str, ...]:
    """Greedy selection: walk x, y, phi of object 1, then object 2, ... and keep
    a coordinate when it raises rank [D_O; E_B] (for Fig. 3(c) this gives the
    paper's zeta = (x_B1, y_B1, phi_B1, y_B2), eq. 27).

    With N an orthonormal basis of Ker D_O, rank [D_O; E_S] = rank D_O + rank N[S],
    so e_k raises the rank iff row k of N is independent of the rows kept so
    far: one SVD of D_O and a Gram-Schmidt over the rows of N."""
    names = coordinate_names(grasp)
    N = kernel if kernel is not None else null_space(D_O)
    d = N.shape[1]
    Q, chosen = np.zeros((d, d)), []
    for k in range(N.shape[0]):
        c = len(chosen)
        if c == d:
            break
        res = N[k] - Q[:, :c] @ (Q[:, :c].T @ N[k])
        res -= Q[:, :c] @ (Q[:, :c].T @ res)  # twice is enough (Kahan)
        nr = np.linalg.norm(res)
        if nr > ZETA_RTOL:
            Q[:, c] = res / nr
            chosen.append(names[k])
    return tuple(chosen)


#: A coordinate is kept when its row of the orthonormal N leaves a residual above this.
ZETA_RTOL = 1e-9


def motion(grasp: Grasp, cm: ConstraintMatrices, I_M: int, kernel: np.ndarray | None = None) -> Motion:
    """Choose zeta (the grasp's own or the default), check eq. 5's full column
    rank and compute B, L. With E_L = 0 the matrix of eq. 5 has full column
    rank iff [D_O; E_B] does, and then B = [D_O; E_B]^+ [0; I], L = D_LB B.
    With N a basis of Ker D_O (`kernel`) and N_z its zeta rows: full column
    rank iff N_z is square and nonsingular, and then B = N N_z^-1."""
    N = kernel if kernel is not None else null_space(cm.D_O)
    zeta = grasp.zeta if grasp.zeta is not None else default_zeta(grasp, cm.D_O, N)
    E_B = selection_matrix(grasp, zeta)
    if len(zeta) != I_M:
        raise GraspError(f"{grasp.source}: zeta: has {len(zeta)} coordinates, the grasp has I_M = {I_M}")
    index = {nm: k for k, nm in enumerate(coordinate_names(grasp))}
    Nz = N[[index[z] for z in zeta]]
    full = False
    if Nz.shape[0] == Nz.shape[1]:
        full = numerical_rank(Nz).rank == Nz.shape[1] if Nz.size else True
        B = N @ np.linalg.solve(Nz, np.eye(I_M)) if full else None
    if not full:
        S = np.vstack([cm.D_O, E_B])
        rhs = np.vstack([np.zeros((cm.D_O.shape[0], I_M)), np.eye(I_M)])
        B, _, rank_S, _ = np.linalg.lstsq(S, rhs, rcond=RANK_RTOL)
        if rank_S < S.shape[1]:
            raise GraspError(
                f"{grasp.source}: zeta: [-D_L D_B; E_L E_B] is not full column rank "
                "(the coordinates are not independent under the object constraints)"
            )
    L = cm.D_LB @ B
    return Motion(zeta=zeta, E_B=E_B, B=B, L=L, rank_L=numerical_rank(L))


def eq6(cm: ConstraintMatrices, E_L: np.ndarray, E_B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 6 literally: [L; B] = [[-D_L, D_B], [E_L, E_B]]^+ [0; I]."""
    top = cm.DL_DB
    big = np.vstack([top, np.hstack([E_L, E_B])])
    I_M = E_B.shape[0]
    rhs = np.vstack([np.zeros((top.shape[0], I_M)), np.eye(I_M)])
    LB = np.linalg.pinv(big) @ rhs
    n_lf = cm.D_L.shape[1]
    return LB[:n_lf], LB[n_lf:]
