"""Batched analysis of many planar grasps of one shape (same objects, fingers
and contact pairs; only numbers differ), for condition maps.

Per cell it gives what `analyze` reports in a map row: I_M, I_I, I_IO (eqs.
4, 14, 15), Conditions 1-3 (eqs. 7, 12, 21) and the margin. The matrices of
eqs. 1-3 are built for all cells at once as stacked numpy arrays, ranks come
from batched SVDs with the tolerance of `rank.RANK_RTOL`, and the small linear
programs of Condition 3 and of the margin are solved cell by cell by a dense
simplex compiled with numba (`simplex.py`: a few microseconds each, where one
`MathematicalProgram` solve costs about a millisecond).

Condition 3 as `forces.condition_3` decides it (docs/decisions/batched-analysis.md, "Condition
maps"): with lambda_1 the object-contact multipliers (the partition of eq. 20
for planar grasps whose object-contact columns of A V are independent), it
holds iff (r > 0) the recession program is feasible, i.e. some internal force
has every lambda_1 > 0, and every zeta-ddot = +-e_k has lambda >= 0 with
D_B^T V lambda = M_B B e; for r = 0 iff every +-e_k has such a lambda.

Cells the batch cannot decide this way (spatial grasps, another partition, a
program that does not finish) are flagged `fallback`; the caller analyses
them with `analyze`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rolldrake.analysis.forces import MARGIN_W_RTOL
from rolldrake.analysis.grasp import Grasp, GraspError
from rolldrake.analysis.rank import RANK_RTOL
from rolldrake.analysis.simplex import condition_3_cells, friction_cells, kappa_cells, margin_cells

#: cells whose object-contact columns of A V are this close to dependent go to `analyze`
_PARTITION_RTOL = 1e-6


@dataclass
class PlanarBatch:
    """N planar grasps of one shape as arrays; the structure is shared."""

    pos: np.ndarray  # (N, m, 2) object centres
    radius: np.ndarray  # (N, m)
    mass: np.ndarray  # (N, m)
    fdir: np.ndarray  # (N, n, 2) unit vectors centre -> finger contact
    fmu: np.ndarray  # (N, n) finger friction
    omu: np.ndarray  # (N, r) friction between objects
    finger_obj: np.ndarray  # (n,) object of each finger contact
    pairs: np.ndarray  # (r, 2) i < l
    names: tuple[str, ...]  # object names
    zeta: tuple[str, ...] | None
    source: str = "<memory>"

    @property
    def N(self) -> int:
        return self.pos.shape[0]

    @property
    def m(self) -> int:
        return self.pos.shape[1]

    @property
    def n(self) -> int:
        return self.fdir.shape[1]

    @property
    def r(self) -> int:
        return len(self.pairs)


def shape_key(g: Grasp) -> tuple:
    """Grasps with equal keys can be analysed in one batch."""
    return (
        g.dimension,
        tuple(o.name for o in g.objects),
        tuple(fc.object for fc in g.finger_contacts),
        tuple((oc.i, oc.l) for oc in g.object_contacts),
        g.zeta,
    )


def batch_from_grasps(grasps: list[Grasp]) -> PlanarBatch:
    """Arrays of validated planar grasps of one shape (see `shape_key`)."""
    g0 = grasps[0]
    if g0.dimension != 2 or any(shape_key(g) != shape_key(g0) for g in grasps):
        raise ValueError("a batch holds planar grasps of one shape")
    return PlanarBatch(
        pos=np.array([[o.position for o in g.objects] for g in grasps]).reshape(len(grasps), g0.m, 2),
        radius=np.array([[o.radius for o in g.objects] for g in grasps]),
        mass=np.array([[o.mass for o in g.objects] for g in grasps]),
        fdir=np.array([[fc.direction for fc in g.finger_contacts] for g in grasps]).reshape(len(grasps), g0.n, 2),
        fmu=np.array([[fc.friction for fc in g.finger_contacts] for g in grasps]).reshape(len(grasps), g0.n),
        omu=np.array([[oc.friction for oc in g.object_contacts] for g in grasps]).reshape(len(grasps), g0.r),
        finger_obj=np.array([fc.object for fc in g0.finger_contacts], dtype=int),
        pairs=np.array([(oc.i, oc.l) for oc in g0.object_contacts], dtype=int).reshape(g0.r, 2),
        names=tuple(o.name for o in g0.objects),
        zeta=g0.zeta,
        source=g0.source,
    )


def _block(p: np.ndarray) -> np.ndarray:
    """(N, 2) contact points -> (N, 2, 3) blocks [[1, 0, -y], [0, 1, x]] (Section VIII-A)."""
    out = np.zeros(p.shape[:-1] + (2, 3))
    out[..., 0, 0] = out[..., 1, 1] = 1.0
    out[..., 0, 2] = -p[..., 1]
    out[..., 1, 2] = p[..., 0]
    return out


def _cone(normal: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """(N, 2) normals, (N,) mu -> (N, 2, 2) edges n +- mu t (cones.cone_edges)."""
    nx, ny = normal[..., 0], normal[..., 1]
    return np.stack([np.stack([nx - mu * ny, nx + mu * ny], -1), np.stack([ny + mu * nx, ny - mu * nx], -1)], -2)


def _ranks(M: np.ndarray):
    """Batched numerical_rank: (rank, singular values)."""
    if M.shape[1] == 0 or M.shape[2] == 0:
        return np.zeros(M.shape[0], dtype=int), np.zeros((M.shape[0], 0))
    s = np.linalg.svd(M, compute_uv=False)
    tol = RANK_RTOL * s[:, :1]
    rank = np.where(s[:, 0] > 0, np.count_nonzero(s > tol, axis=1), 0)
    return rank, s


@dataclass
class BatchResult:
    """Per cell: the map columns, `error` ('' or the one-line reason) and
    `fallback` (True: not decided here, analyse with `analyze`)."""

    I_M: np.ndarray
    I_I: np.ndarray
    I_IO: np.ndarray
    condition_1: np.ndarray
    condition_2: np.ndarray
    condition_3: np.ndarray  # 1, 0, or -1 (undefined: Condition 2 fails)
    margin: np.ndarray  # NaN when Condition 2 fails
    error: np.ndarray  # object array of str
    fallback: np.ndarray


@dataclass
class ForceData:
    """What the margin function sees for the cells where Condition 2 holds:
    D = D_B^T V (N, 3m, nv), the cone matrices V, the number of finger-cone
    columns, the batch itself, Condition 3 (1/0) and the squeeze program's
    t* and witness y (`simplex.margin_cells`)."""

    D: np.ndarray
    V: np.ndarray
    n_finger_cols: int
    batch: PlanarBatch
    cells: np.ndarray  # indices into the batch
    condition_3: np.ndarray | None = None  # (N,) int8
    squeeze_t: np.ndarray | None = None  # (N,)
    squeeze_y: np.ndarray | None = None  # (N, nv)


def _clean(t: np.ndarray) -> np.ndarray:
    """As forces._clean: below 1e-9 shown as 0, at most 1."""
    return np.where(t < 1e-9, 0.0, np.minimum(t, 1.0))


def squeeze_margin(fd: ForceData) -> tuple[np.ndarray, np.ndarray]:
    """The older margin (the squeeze program's t*, in [0, 1]), per
    cell; and a mask of cells it could not solve. Not what `analyze` reports
    now: kept for comparison (pass as `analyze_batch(b, margin=...)`)."""
    t, _, ok = margin_cells(np.ascontiguousarray(fd.D))
    return _clean(t), ~ok


def friction_margin(fd: ForceData, exact: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The margin of `forces.condition_3` (docs/decisions/friction-margin.md, "Friction
    margin"): 1 - kappa*, kappa* the least fraction of the friction
    coefficients with which a pure internal force presses every contact
    inside its cone; 0 where Condition 3 fails. For planar contacts,
    `simplex.kappa_cells` computes kappa* exactly (Dinkelbach's iteration, checked by
    one phase-1 program just below it) with the feasibility rule of
    `forces.friction_margin` (w* >= MARGIN_W_RTOL); the few cells whose check fails, and
    every cell with exact=False (the reference), are bisected by `simplex.friction_cells`
    to 2**-14 from above. kappa* < 1 iff an internal force
    has every cone multiplier > 0, i.e. iff the squeeze program's t* > 0: only
    those cells need programs; the bisection's upper end starts at that witness'
    ratio. Also a mask of cells it could not solve."""
    N = len(fd.cells)
    kappa = np.ones(N)
    fail = np.zeros(N, dtype=bool)
    go = np.flatnonzero((fd.condition_3 == 1) & (fd.squeeze_t > 0))
    if len(go):
        D = np.ascontiguousarray(fd.D[go])
        if exact:
            k, status = kappa_cells(D, MARGIN_W_RTOL)
            kappa[go] = k
            bisect = status >= 2
        else:
            bisect = np.ones(len(go), dtype=bool)
        if bisect.any():
            sel = go[bisect]
            k, ok = friction_cells(
                np.ascontiguousarray(fd.D[sel]), np.ascontiguousarray(fd.squeeze_y[sel]), MARGIN_W_RTOL
            )
            kappa[sel] = k
            fail[sel] = ~ok
    return np.where(fd.condition_3 == 1, _clean(1.0 - kappa), 0.0), fail


def friction_margin_bisection(fd: ForceData) -> tuple[np.ndarray, np.ndarray]:
    """`friction_margin` by bisection alone (the reference the exact margin is tested against)."""
    return friction_margin(fd, exact=False)


#: the margin function used by `analyze_batch` (swap for another definition of
#: margin; `reference_row` must then read the same quantity from a Report)
MARGIN = friction_margin


def analyze_batch(b: PlanarBatch, margin=None) -> BatchResult:
    """Analyse every cell of a planar batch (see the module docstring)."""
    margin = margin or MARGIN
    N, m, n, r = b.N, b.m, b.n, b.r
    km, cn, cr = 3 * m, 2 * n, 2 * r
    # eqs. 29-30
    D_LB = np.zeros((N, cn, km))
    for j in range(n):
        i = b.finger_obj[j]
        D_LB[:, 2 * j : 2 * j + 2, 3 * i : 3 * i + 3] = _block(b.radius[:, i, None] * b.fdir[:, j])
    D_O = np.zeros((N, cr, km))
    n_li = np.zeros((N, r, 2))
    for t, (i, l) in enumerate(b.pairs):
        d = b.pos[:, i] - b.pos[:, l]
        n_li[:, t] = d / np.linalg.norm(d, axis=1, keepdims=True)
        D_O[:, 2 * t : 2 * t + 2, 3 * i : 3 * i + 3] = _block(-b.radius[:, i, None] * n_li[:, t])
        D_O[:, 2 * t : 2 * t + 2, 3 * l : 3 * l + 3] = -_block(b.radius[:, l, None] * n_li[:, t])
    D_B = np.concatenate([D_LB, D_O], axis=1)
    rank_D_O, s_O = _ranks(D_O)
    rank_D_B, _ = _ranks(D_B)
    # rank [-D_L D_B] = cn + rank D_O, since D_L = [I; 0] (eq. 3)
    I_M = km - rank_D_O
    I_I = (cn + cr) - rank_D_B
    I_IO = cr - rank_D_O
    cond2 = I_IO == 0
    cond1 = np.zeros(N, dtype=bool)
    cond3 = np.full(N, -1, dtype=np.int8)
    marg = np.full(N, np.nan)
    error = np.full(N, "", dtype=object)
    fallback = np.zeros(N, dtype=bool)

    # zeta (eq. 5): the grasp's own or the greedy default, per cell
    names = [f"{o}.{c}" for o in b.names for c in ("x", "y", "phi")]
    if b.zeta is not None:
        sel = np.zeros((N, km), dtype=bool)
        sel[:, [names.index(z) for z in b.zeta]] = True
        order = np.tile(np.array([names.index(z) for z in b.zeta]), (N, 1))
    else:
        sel, order = _default_zeta(D_O, rank_D_O, s_O)
    zeta_len = sel.sum(axis=1)
    bad_len = zeta_len != I_M
    for c in np.flatnonzero(bad_len):
        error[c] = f"zeta: has {zeta_len[c]} coordinates, the grasp has I_M = {I_M[c]}"

    # group cells by zeta (ordered coordinates), then B, L, Condition 1, Condition 3
    keys = {}
    for c in np.flatnonzero(~bad_len):
        keys.setdefault(tuple(order[c, : zeta_len[c]]), []).append(c)
    M_diag = np.stack([b.mass, b.mass, 0.5 * b.mass * b.radius**2], -1).reshape(N, km)
    V = np.zeros((N, cn + cr, cn + cr))
    for j in range(n):
        V[:, 2 * j : 2 * j + 2, 2 * j : 2 * j + 2] = _cone(-b.fdir[:, j], b.fmu[:, j])
    for t in range(r):
        V[:, cn + 2 * t : cn + 2 * t + 2, cn + 2 * t : cn + 2 * t + 2] = _cone(n_li[:, t], b.omu[:, t])
    for zeta, cells in keys.items():
        cells = np.array(cells)
        k = len(zeta)
        E = np.zeros((k, km))
        E[np.arange(k), list(zeta)] = 1.0
        S = np.concatenate([D_O[cells], np.broadcast_to(E, (len(cells), k, km))], axis=1)
        rhs = np.zeros((cr + k, k))
        rhs[cr:] = np.eye(k)
        rank_S, _ = _ranks(S)
        notfull = rank_S < km
        for c in cells[notfull]:
            error[c] = (
                "zeta: [-D_L D_B; E_L E_B] is not full column rank "
                "(the coordinates are not independent under the object constraints)"
            )
        cells, S = cells[~notfull], S[~notfull]
        if not len(cells):
            continue
        if S.shape[1] == S.shape[2]:
            Bm = np.linalg.solve(S, rhs)
        else:
            Bm = np.linalg.pinv(S, rcond=RANK_RTOL) @ rhs
        L = D_LB[cells] @ Bm
        rank_L, _ = _ranks(L)
        cond1[cells] = rank_L == k
        c2 = cond2[cells]
        cells, Bm = cells[c2], Bm[c2]
        if not len(cells):
            continue
        D_B_c, V_c = D_B[cells], V[cells]
        D = np.transpose(D_B_c, (0, 2, 1)) @ V_c  # D_B^T V
        W = M_diag[cells, :, None] * Bm  # M_B B
        if r:
            # eq. 10 (at rest): A = D_O M^-1 D_B^T; the object-contact columns of A V must be the partition
            AV = (D_O[cells] / M_diag[cells, None, :]) @ D
            AV1 = AV[:, :, cn:]
            s1 = np.linalg.svd(AV1, compute_uv=False)
            scale = np.linalg.norm(AV, axis=(1, 2))
            odd = s1[:, -1] <= _PARTITION_RTOL * scale
            fallback[cells[odd]] = True
        t_sq, y_sq, sq_ok = margin_cells(np.ascontiguousarray(D))
        t_sq = _clean(t_sq)
        # an internal force with every multiplier > 0 (squeeze t* > 0) makes the recession program
        # feasible and {D lambda: lambda >= 0} = range D = R^3m when D_B has full column rank:
        # Condition 3 holds; the other cells solve the programs
        quick = (t_sq > 0) & (rank_D_B[cells] == km)
        cond3[cells[quick]] = 1
        slow = ~quick
        c3, ok = condition_3_cells(np.ascontiguousarray(D[slow]), np.ascontiguousarray(W[slow]), cn)
        cond3[cells[slow]] = c3
        fallback[cells[slow][~ok]] = True
        fd = ForceData(
            D=D, V=V_c, n_finger_cols=cn, batch=b, cells=cells, condition_3=cond3[cells], squeeze_t=t_sq, squeeze_y=y_sq
        )
        t, m_fail = margin(fd)
        marg[cells] = t
        fallback[cells[m_fail | ~sq_ok]] = True
    return BatchResult(I_M, I_I, I_IO, cond1, cond2, cond3, marg, error, fallback)


def _default_zeta(D_O: np.ndarray, rank_D_O: np.ndarray, s_O: np.ndarray):
    """motion.default_zeta for every cell: walk x, y, phi of object 1, 2, ...
    and keep a coordinate when it raises rank [D_O; E_B]. A coordinate raises
    it when it is not in the row space so far, judged by its distance from
    that space (an orthonormal basis kept per cell) against RANK_RTOL."""
    N, cr, km = D_O.shape
    Q = np.zeros((N, km, km))  # orthonormal rows spanning the rows so far
    if cr:
        _, _, Vt = np.linalg.svd(D_O)
        keep = np.arange(km)[None, :] < rank_D_O[:, None]
        Q[:, : Vt.shape[1]] = Vt * keep[:, : Vt.shape[1], None]
    tol = RANK_RTOL * np.maximum(1.0, s_O[:, 0] if s_O.shape[1] else 0.0)
    rank = rank_D_O.copy()
    sel = np.zeros((N, km), dtype=bool)
    order = np.zeros((N, km), dtype=int)
    count = np.zeros(N, dtype=int)
    for k in range(km):
        e = np.zeros(km)
        e[k] = 1.0
        res = e[None, :] - np.einsum("nij,nj->ni", np.transpose(Q, (0, 2, 1)), Q[:, :, k])
        nr = np.linalg.norm(res, axis=1)
        take = (rank < km) & (nr > tol)
        idx = np.flatnonzero(take)
        Q[idx, rank[idx]] = res[idx] / nr[idx, None]
        rank[idx] += 1
        sel[idx, k] = True
        order[idx, count[idx]] = k
        count[idx] += 1
    return sel, order


# ---------------------------------------------------------------- the reference, per cell


def reference_row(grasp: Grasp) -> dict:
    """One map row from `analyze` (the slow path and the tests' reference)."""
    from rolldrake.analysis.report import analyze

    try:
        rep = analyze(grasp)
    except GraspError as e:
        return error_row(str(e), grasp.source)
    c3 = rep.condition_3_result
    return {
        "I_M": rep.I_M,
        "I_I": rep.I_I,
        "I_IO": rep.I_IO,
        "condition_1": bool(rep.condition_1),
        "condition_2": bool(rep.condition_2),
        "condition_3": None if c3 is None else bool(c3.satisfied),
        "margin": None if c3 is None else float(c3.margin),
        "error": "",
    }


def error_row(message: str, source: str = "") -> dict:
    """A row for an invalid cell: no numbers, the reason without the file name."""
    if source and message.startswith(source + ": "):
        message = message[len(source) + 2 :]
    return {
        "I_M": None,
        "I_I": None,
        "I_IO": None,
        "condition_1": None,
        "condition_2": None,
        "condition_3": None,
        "margin": None,
        "error": message,
    }


def batch_rows(res: BatchResult) -> list[dict]:
    """BatchResult -> rows like `reference_row` (fallback cells are None)."""
    rows = []
    for c in range(len(res.I_M)):
        if res.fallback[c]:
            rows.append(None)
        elif res.error[c]:
            rows.append(error_row(res.error[c]))
        else:
            c3 = int(res.condition_3[c])
            rows.append(
                {
                    "I_M": int(res.I_M[c]),
                    "I_I": int(res.I_I[c]),
                    "I_IO": int(res.I_IO[c]),
                    "condition_1": bool(res.condition_1[c]),
                    "condition_2": bool(res.condition_2[c]),
                    "condition_3": None if c3 < 0 else bool(c3),
                    "margin": None if c3 < 0 else float(res.margin[c]),
                    "error": "",
                }
            )
    return rows


__all__ = [
    "PlanarBatch",
    "BatchResult",
    "ForceData",
    "MARGIN",
    "analyze_batch",
    "batch_from_grasps",
    "batch_rows",
    "friction_margin",
    "friction_margin_bisection",
    "reference_row",
    "shape_key",
    "squeeze_margin",
]
