"""Contact forces: dependency (eq. 10), Condition 2 (eq. 12)
and Condition 3 (eq. 21, Appendix III) with its direct form and a margin.

By default Condition 3 is evaluated at rest, p_B-dot = 0: h_B = 0 and b = 0, hence
lambda_1-hat = lambda_1 (docs/decisions/condition-3-program.md). At a moving state
Condition3Problem takes h-hat_B and b (docs/decisions/condition-3-at-speed.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rolldrake.analysis.cones import block_diag
from rolldrake.analysis.lp import Block, LPStatus, solve_blocks


def times_block_diag(M: np.ndarray, blocks: list[np.ndarray]) -> np.ndarray:
    """M @ block_diag(blocks), block by block."""
    out = np.empty((M.shape[0], sum(b.shape[1] for b in blocks)))
    r = c = 0
    for b in blocks:
        out[:, c : c + b.shape[1]] = M[:, r : r + b.shape[0]] @ b
        r, c = r + b.shape[0], c + b.shape[1]
    return out


def sparse_rows_times(M: np.ndarray, X: np.ndarray) -> np.ndarray:
    """M @ X for an M with few non-zeros per row (D_O: two objects per contact)."""
    out = np.empty((M.shape[0], X.shape[1]))
    for i, row in enumerate(M):
        nz = np.flatnonzero(row)
        out[i] = row[nz] @ X[nz]
    return out


#: Multipliers count as non-negative above -LAMBDA_RTOL * force scale.
LAMBDA_RTOL = 1e-7


def dependency(D_LB, D_O, M_B, h_B=None, DOdot_pB=None):
    """A f_C = b (eq. 10): A = [D_O M^-1 D_LB^T, D_O M^-1 D_O^T],
    b = D_O M^-1 h_B - D_O-dot p_B-dot."""
    DOMinv = D_O / np.diag(M_B)  # D_O M^-1, M_B diagonal (eq. 8)
    A = DOMinv @ np.vstack([D_LB, D_O]).T
    b = np.zeros(D_O.shape[0])
    if h_B is not None:
        b = b + DOMinv @ h_B
    if DOdot_pB is not None:
        b = b - DOdot_pB
    return A, b


def partition(AV: np.ndarray, n_finger_cols: int) -> np.ndarray:
    """Indices of V_1: columns making A V_1 square and nonsingular (eq. 20).

    Object-contact columns are tried first, so lambda_1 holds the forces
    between objects that eq. 11 determines; finger columns fill any gap."""
    rows, cols = AV.shape
    order = list(range(n_finger_cols, cols)) + list(range(n_finger_cols))
    scale = max(np.linalg.norm(AV), 1e-300)
    Q, chosen = np.zeros((rows, 0)), []
    for k in order:
        if len(chosen) == rows:
            break
        a = AV[:, k]
        res = a - Q @ (Q.T @ a)
        nr = np.linalg.norm(res)
        if nr > 1e-9 * scale:
            Q = np.column_stack([Q, res / nr])
            chosen.append(k)
    if len(chosen) < rows:
        raise ValueError("A V has no nonsingular square partition (Condition 2 fails)")
    return np.array(chosen, dtype=int)


@dataclass(frozen=True)
class Direction:
    """One LP of eq. 21 for zeta-ddot = sign * e_k."""

    k: int
    sign: int
    status: str  # "optimal" or "infeasible"
    z: float | None  # optimum of eq. 21: min lambda_1 (capped)
    lambda_1: np.ndarray | None
    lambda_2: np.ndarray | None

    @property
    def feasible(self) -> bool:
        return self.status == LPStatus.OPTIMAL and self.lambda_1 is not None


@dataclass(frozen=True)
class Condition3:
    satisfied: bool
    directions: tuple[Direction, ...]
    pair_k: int | None  # a k with lambda_1+k + lambda_1-k > 0 (Appendix III)
    unbounded: bool  # eq. 21 is unbounded: lambda_1 can grow without limit
    margin: float  # see `condition_3`
    squeeze_kappa: float  # the cones of friction kappa mu in which squeeze_lambda are multipliers
    squeeze_lambda: (
        np.ndarray | None
    )  # its multipliers in those cones, each <= 1 (None: no such force, or Condition 3 fails)
    squeeze: np.ndarray | None  # f_C = V(kappa) lambda of the best internal force
    z_cap: float
    tol: float


class Condition3Problem:
    """The data of eqs. 18-21 for one grasp, at rest unless h_hat and b are given.

    Eq. 21 is posed with lambda_1 kept as variables: D_B^T V lambda = M_B B e + h-hat_B
    (eq. 19) with lambda_2 >= 0 and lambda_1 free, maximize z <= lambda_1.
    Eliminating lambda_1 by eq. 20 (A V lambda = b, implied by the first
    equation since D_O B = 0 and D_O M^-1 h-hat_B = b) gives the paper's dense
    form; `eq21_dense` keeps it (at rest) for checking. h-hat_B = h_B + M_B a_v
    (`constraints.velocity_acceleration`), b of eq. 10; the pair test uses
    lambda_1-hat = lambda_1 - (A V_1)^-1 b.
    """

    def __init__(self, D_LB, D_O, M_B, B, cones, n_finger_contacts, h_hat=None, b=None):
        self.D_B = np.vstack([D_LB, D_O])
        self.M_B, self.B = M_B, B
        self.cones = list(cones)
        self.cone_sizes = [c.shape[1] for c in cones]
        # V = V_n + V_t: each edge's normal part (the contact normal, no moment) and its
        # friction part (mu t, or the torsion); V_n + kappa V_t are the cones of friction kappa mu
        self.normal_cones = []
        for c in cones:
            nc = c.copy()
            f_rows = 2 if c.shape[0] == 2 else 3
            nc[:f_rows] = c[:f_rows].mean(axis=1, keepdims=True)
            nc[f_rows:] = 0.0
            self.normal_cones.append(nc)
        self.planar = cones[0].shape[0] == 2 if cones else True
        self.n_finger_cols = sum(self.cone_sizes[:n_finger_contacts])
        # products with the block-diagonal V by blocks and with D_O by its few
        # non-zeros per row: O(m^2), not the O(m^3) of dense products
        self.DBtV = times_block_diag(self.D_B.T, self.cones)
        self.DBtV_n = times_block_diag(self.D_B.T, self.normal_cones)
        self.DBtV_t = self.DBtV - self.DBtV_n
        DOMinv = D_O / np.diag(M_B)  # D_O M^-1, M_B diagonal (eq. 8)
        self.AV = sparse_rows_times(DOMinv, self.DBtV)  # A V, A of eq. 10
        self._A_parts = (D_LB, D_O, M_B)
        n_obj_cols = self.DBtV.shape[1] - self.n_finger_cols
        if D_O.shape[0] == 0:
            self.i1 = np.zeros(0, dtype=int)
        elif n_obj_cols == D_O.shape[0]:
            # planar: A V_O = D_O M^-1 D_O^T V_O is nonsingular (Condition 2: D_O has full row
            # rank; each 2x2 V_Ot has det -2 mu), so V_1 is exactly the object-contact columns
            self.i1 = np.arange(self.n_finger_cols, self.DBtV.shape[1])
        else:
            self.i1 = partition(self.AV, self.n_finger_cols)
        mask = np.ones(self.DBtV.shape[1], dtype=bool)
        mask[self.i1] = False
        self.i2 = np.flatnonzero(mask)
        self.scale = max(np.linalg.norm(M_B @ B), 1e-300)
        self.z_cap = 10.0 * self.scale
        self.tol = LAMBDA_RTOL * self.scale
        self.h_hat = np.zeros(M_B.shape[0]) if h_hat is None else np.asarray(h_hat, float)
        self.b = np.zeros(D_O.shape[0]) if b is None else np.asarray(b, float)
        at_speed = len(self.i1) and np.any(self.b)
        self.lambda_1_b = np.linalg.solve(self.AV[:, self.i1], self.b) if at_speed else np.zeros(len(self.i1))

    @property
    def V(self) -> np.ndarray:
        """V = diag(V_1 ... V_n, V_O1 ... V_Or) (eq. 18), dense."""
        return block_diag(self.cones)

    @property
    def V_n(self) -> np.ndarray:
        return block_diag(self.normal_cones)

    @property
    def V_t(self) -> np.ndarray:
        return self.V - self.V_n

    @property
    def A(self) -> np.ndarray:
        return dependency(*self._A_parts)[0]

    def V_kappa_times(self, kappa: float, y: np.ndarray) -> np.ndarray:
        """(V_n + kappa V_t) y, by blocks."""
        out, k = [], 0
        for c, nc in zip(self.cones, self.normal_cones):
            e = c.shape[1]
            out.append((nc + kappa * (c - nc)) @ y[k : k + e])
            k += e
        return np.concatenate(out) if out else np.zeros(0)

    @property
    def I_M(self) -> int:
        return self.B.shape[1]

    @property
    def n_lambda(self) -> int:
        return self.DBtV.shape[1]

    def targets(self):
        for sign in (1, -1):
            for k in range(self.I_M):
                e = np.zeros(self.I_M)
                e[k] = sign
                yield k, sign, e

    def _lambda_1_rows(self) -> np.ndarray:
        """Rows lambda_1 - z >= 0 over the variables (lambda, z)."""
        n1, nv = len(self.i1), self.n_lambda
        rows = np.zeros((n1, nv + 1))
        rows[np.arange(n1), self.i1] = 1.0
        rows[:, nv] = -1.0
        return rows

    def _bounds(self, top: float):
        lb = np.zeros(self.n_lambda + 1)
        lb[self.i1] = -np.inf  # lambda_1 is not sign-constrained in eq. 21
        lb[-1] = -np.inf
        ub = np.full(self.n_lambda + 1, np.inf)
        ub[-1] = top
        return lb, ub

    def direction_block(self, e) -> Block:
        """Eq. 21 for zeta-ddot = e: max z s.t. D_B^T V lambda = M_B B e + h-hat_B,
        lambda_2 >= 0, lambda_1 >= z, with z <= z_cap so a grasp whose
        lambda_1 can grow forever still returns a witness."""
        lb, ub = self._bounds(self.z_cap)
        return Block(
            A_eq=np.hstack([self.DBtV, np.zeros((self.DBtV.shape[0], 1))]),
            b_eq=self.M_B @ self.B @ e + self.h_hat,
            A_in=self._lambda_1_rows(),
            b_in=np.zeros(len(self.i1)),
            lb=lb,
            ub=ub,
            c=np.eye(1, self.n_lambda + 1, self.n_lambda).ravel(),
        )

    def recession_block(self, direction: Block | None = None) -> Block:
        """max s <= 1 s.t. D_B^T V d = 0, d_2 >= 0, d_1 >= s: s* > 0 iff eq. 21
        is unbounded (an internal force pushes every lambda_1 up). Shares the
        matrices of a direction block when one is given."""
        d = direction if direction is not None else self.direction_block(np.zeros(self.I_M))
        ub = d.ub.copy()
        ub[-1] = 1.0
        return Block(d.A_eq, np.zeros_like(d.b_eq), d.A_in, d.b_in, d.lb, ub, d.c)

    def squeeze_block(self, kappa: float) -> Block:
        """The margin's LP at friction ratio kappa: max w s.t. D_B^T V(kappa) y = 0
        (a pure internal force, eq. 13, in the cones of friction kappa mu,
        V(kappa) = V_n + kappa V_t), every contact's normal force sum(y_c) >= w,
        0 <= y <= 1 (a scale of order one for the solver). w* > 0 iff some
        internal force presses every contact inside those cones."""
        nv, nb = self.n_lambda, self.DBtV.shape[0]
        nc = len(self.cone_sizes)
        A_in = np.zeros((nc, nv + 1))
        start = np.cumsum([0] + self.cone_sizes)
        for c in range(nc):
            A_in[c, start[c] : start[c + 1]] = 1.0
        A_in[:, nv] = -1.0
        return Block(
            A_eq=np.hstack([self.DBtV_n + kappa * self.DBtV_t, np.zeros((nb, 1))]),
            b_eq=np.zeros(nb),
            A_in=A_in,
            b_in=np.zeros(nc),
            lb=np.zeros(nv + 1),
            ub=np.r_[np.ones(nv), np.inf],
            c=np.eye(1, nv + 1, nv).ravel(),
        )

    def interior_block(self) -> Block:
        """max t s.t. D_B^T V y = 0 (an internal force), y >= t, mean(y) <= 1,
        written with y = s + t, s >= 0: t* > 0 iff an internal force has every
        cone multiplier strictly positive."""
        nv, nb = self.n_lambda, self.DBtV.shape[0]
        A_in = np.full((1, nv + 1), -1.0 / nv)
        A_in[0, nv] = -1.0
        return Block(
            A_eq=np.hstack([self.DBtV, self.DBtV.sum(axis=1, keepdims=True)]),
            b_eq=np.zeros(nb),
            A_in=A_in,
            b_in=np.array([-1.0]),
            lb=np.concatenate([np.zeros(nv), [-np.inf]]),
            ub=np.concatenate([np.full(nv, np.inf), [1.0]]),
            c=np.eye(1, nv + 1, nv).ravel(),
        )

    def friction_ratio(self, kappa: float, y: np.ndarray) -> float:
        """The largest |f_t| / (mu f_n) over the contacts of f = V(kappa) y:
        exact for planar contacts, kappa itself for spatial ones."""
        if not self.planar:
            return kappa
        start = np.cumsum([0] + self.cone_sizes)
        worst = 0.0
        for c in range(len(self.cone_sizes)):
            a, b = y[start[c] : start[c + 1]]
            worst = max(worst, kappa * abs(a - b) / (a + b))
        return worst

    def eq21_dense(self):
        """The paper's eliminated form: lambda_1 = P lambda_2 (eq. 20, b = 0)
        and M_B B e = H lambda_2 with H = D_B^T V_2 - D_B^T V_1 (A V_1)^-1 A V_2."""
        AV1, AV2 = self.AV[:, self.i1], self.AV[:, self.i2]
        P = -np.linalg.solve(AV1, AV2) if len(self.i1) else np.zeros((0, len(self.i2)))
        H = self.DBtV[:, self.i2] + self.DBtV[:, self.i1] @ P
        return P, H


#: Above this many entries in one direction LP, Condition 3 first tries `_interior_witnesses`.
LARGE_LP_ENTRIES = 20_000


def _interior_witnesses(p: Condition3Problem, E: np.ndarray):
    """Witnesses of eq. 21 without 2 I_M LPs, when an internal force d has every
    cone multiplier strictly positive (one LP, `interior_block`): then every
    direction's minimum-norm solution x of D_B^T V x = M_B B e plus t d, t
    just large enough, has lambda_2 >= 0 and lambda_1 >= z_cap, the optimum
    the LPs would reach, and eq. 21 is unbounded. None when no such d exists
    or some M_B B e is not in the range of D_B^T V (then the LPs decide).
    The solve uses G = D_B^T V V^T D_B, assembled contact by contact."""
    status, sol = solve_blocks([p.interior_block()])
    if status != LPStatus.OPTIMAL:
        return None
    w = float(sol[0][-1])
    if w <= 1e-6:
        return None
    d = sol[0][:-1] + w
    R = p.M_B @ p.B @ E.T + p.h_hat[:, None]  # one column per direction
    D_B, nb = p.D_B, p.D_B.shape[1]
    G = np.zeros((nb, nb))
    rows = 0
    for cone in p.cones:
        c = cone.shape[0]
        Dc = D_B[rows : rows + c]
        cols = np.flatnonzero(np.any(Dc != 0, axis=0))
        Dcc = Dc[:, cols]
        G[np.ix_(cols, cols)] += Dcc.T @ (cone @ cone.T) @ Dcc
        rows += c
    try:
        Y = np.linalg.solve(G, R)
    except np.linalg.LinAlgError:
        return None
    X = times_block_diag(sparse_rows_times(D_B, Y).T, p.cones).T  # V^T D_B Y
    if np.linalg.norm(p.DBtV @ X - R) > 1e-9 * max(np.linalg.norm(R), 1e-300):
        return None
    need = np.where(np.isin(np.arange(p.n_lambda), p.i1), p.z_cap, 0.0)
    sols = []
    for x in X.T:
        t = max(0.0, float(np.max((need - x) / d)))
        sols.append(np.r_[x + t * d, p.z_cap])
    return sols, (1.0 if len(p.i1) else 0.0)


def condition_3(problem: Condition3Problem) -> Condition3:
    """Condition 3: eq. 21 has, for every zeta-ddot = +-e_k, a solution with
    lambda_1 >= 0, and lambda_1+k + lambda_1-k > 0 for at least one k.

    All 2 I_M programs, the recession program and the squeeze program are
    solved in one call. If that joint program is infeasible, each direction is
    solved alone to report which ones fail, and the squeeze alone.

    margin (in [0, 1]) is the friction margin 1 - kappa*: kappa* is the least
    fraction of every contact's friction coefficient with which some internal
    force (D_B^T f = 0) still presses every contact (fingers and between
    objects) inside cones of friction kappa mu (`friction_margin`). 1: a pure
    normal squeeze exists (no friction needed); 0 when Condition 3 fails.
    It grows with friction: mu -> c mu turns kappa* into kappa*/c.
    """
    p = problem
    targets = list(p.targets())
    n1 = len(p.i1)
    E = np.array([e for _, _, e in targets])
    base = p.direction_block(E[0])
    stacks = base.stacked(E @ (p.M_B @ p.B).T + p.h_hat)
    recession = [p.recession_block(base)] if n1 else []
    fast = _interior_witnesses(p, E) if base.size * base.rows > LARGE_LP_ENTRIES else None
    if fast is not None:
        status, (dir_sols, s_star) = "interior", fast
    else:
        status, sols = solve_blocks(stacks + recession)
    if status == "interior":
        pass
    elif status == LPStatus.OPTIMAL:
        dir_sols = list(np.vstack([s.reshape(-1, p.n_lambda + 1) for s in sols[: len(stacks)]]))
        s_star = float(sols[len(stacks)][-1]) if n1 else 0.0
    else:
        dir_sols = []
        for _, _, e in targets:
            st, one = solve_blocks([p.direction_block(e)])
            dir_sols.append(one[0] if st == LPStatus.OPTIMAL else None)
        s_star = None
        if n1:
            st, one = solve_blocks([p.recession_block()])
            s_star = float(one[0][-1])
    directions = []
    for (k, sign, _), sol in zip(targets, dir_sols):
        if sol is None:
            directions.append(Direction(k, sign, LPStatus.INFEASIBLE, None, None, None))
            continue
        lam = sol[:-1]
        directions.append(Direction(k, sign, LPStatus.OPTIMAL, float(sol[-1]), lam[p.i1], lam[p.i2]))
    all_nonneg = all(d.feasible and (n1 == 0 or d.z >= -p.tol) for d in directions)
    pair_k = None
    if all_nonneg:
        if n1 == 0:
            pair_k = 0
        else:
            L1 = np.array([d.lambda_1 for d in directions]) - p.lambda_1_b  # lambda_1-hat
            ok = np.flatnonzero(np.all(L1[: p.I_M] + L1[p.I_M :] > p.tol, axis=1))
            pair_k = int(ok[0]) if ok.size else None
    satisfied = all_nonneg and pair_k is not None
    kappa, kappa_y, y = friction_margin(p) if satisfied else (1.0, 1.0, None)  # the margin is 0 without Condition 3
    return Condition3(
        satisfied=satisfied,
        directions=tuple(directions),
        pair_k=pair_k,
        unbounded=bool(s_star is not None and s_star > 1e-9),
        margin=_clean(1.0 - kappa) if satisfied and y is not None else 0.0,
        squeeze_kappa=kappa_y,
        squeeze_lambda=y,
        squeeze=None if y is None else p.V_kappa_times(kappa_y, y),
        z_cap=p.z_cap,
        tol=p.tol,
    )


def condition_3_direct(problem: Condition3Problem) -> tuple[list[bool], bool]:
    """The direct form: for each zeta-ddot = +-e_k, is there lambda >= 0 with
    D_B^T V lambda = M_B B zeta-ddot + h-hat_B and A V lambda = b?  Also returns whether
    an internal force (D_B^T V lambda = 0, lambda >= 0) keeps every
    object-contact multiplier strictly positive, the counterpart of the pair test."""
    p = problem
    nv = p.n_lambda
    n_b, n_a = p.DBtV.shape[0], p.AV.shape[0]
    feas = []
    for _, _, e in p.targets():
        blk = Block(
            A_eq=np.vstack([p.DBtV, p.AV]),
            b_eq=np.concatenate([p.M_B @ p.B @ e + p.h_hat, p.b]),
            A_in=np.zeros((0, nv)),
            b_in=np.zeros(0),
            lb=np.zeros(nv),
            ub=np.full(nv, np.inf),
            c=np.zeros(nv),
        )
        feas.append(solve_blocks([blk])[0] == LPStatus.OPTIMAL)
    if n_a == 0:
        return feas, True
    obj_cols = np.arange(p.n_finger_cols, nv)
    A_in = np.zeros((len(obj_cols), nv))
    A_in[np.arange(len(obj_cols)), obj_cols] = 1.0
    blk = Block(
        A_eq=p.DBtV,
        b_eq=np.zeros(n_b),
        A_in=A_in,
        b_in=np.ones(len(obj_cols)),
        lb=np.zeros(nv),
        ub=np.full(nv, np.inf),
        c=np.zeros(nv),
    )
    return feas, solve_blocks([blk])[0] == LPStatus.OPTIMAL


def _clean(t: float) -> float:
    """The margin with LP round-off below 1e-9 shown as 0."""
    return 0.0 if t < 1e-9 else min(t, 1.0)


#: kappa points of each refinement round of `friction_margin` and the number of
#: rounds: kappa* is bracketed to 1 / 16**3 (then, planar, the witness' own ratio
#: is exact). Large problems (one LP per kappa) bisect instead, as finely.
MARGIN_GRID, MARGIN_ROUNDS = 15, 3
MARGIN_BISECTIONS = 12
#: A kappa counts as feasible when the squeeze LP's w* (multipliers <= 1) exceeds this.
MARGIN_W_RTOL = 1e-4
#: kappa = 0 is solved as this: CLP returns w* = 0 for the exactly duplicate edge
#: columns of V_n (a pure normal squeeze of Fig. 3(c) is found at 1e-9).
KAPPA_FLOOR = 1e-9


#: Planar grasps with at most this many contacts get kappa* exactly from `simplex.kappa_star`
#: (a dense tableau of about (3 m + 5 nc) x (13 nc) entries); larger ones use CLP's bisection.
EXACT_MAX_CONTACTS = 24


def friction_margin(p: Condition3Problem) -> tuple[float, float, np.ndarray | None]:
    """(kappa, kappa_y, y): kappa* the least friction ratio at which the squeeze LP
    (`squeeze_block`) presses every contact with w* >= MARGIN_W_RTOL, y its multipliers in
    the cones of friction kappa_y mu (kappa_y = kappa); (1, 1, None) if none does even with
    the full cones. Planar grasps (up to EXACT_MAX_CONTACTS contacts): exactly, by
    Dinkelbach's iteration on the linear-fractional form (`simplex.kappa_star`,
    docs/decisions/friction-margin.md); others: `friction_margin_bisection`."""
    nc = len(p.cone_sizes)
    if not (p.planar and all(s == 2 for s in p.cone_sizes) and 0 < nc <= EXACT_MAX_CONTACTS):
        return friction_margin_bisection(p)
    from rolldrake.analysis.simplex import kappa_certified  # numba: loaded at the first margin, not on import

    kappa, y, status = kappa_certified(np.ascontiguousarray(p.DBtV), MARGIN_W_RTOL)
    if status in (2, 3):
        return friction_margin_bisection(p)
    if status == 1:
        return 1.0, 1.0, None
    return kappa, kappa, y


def friction_margin_bisection(p: Condition3Problem) -> tuple[float, float, np.ndarray | None]:
    """The reference of `friction_margin`, by search rather than exactly (the margin
    before it was computed exactly; spatial and large grasps still use it).
    (kappa, kappa_y, y): the smallest friction ratio kappa found at which
    the squeeze LP (`squeeze_block`) presses every contact, and its multipliers
    y in the cones of friction kappa_y mu; (1, 1, None) if none does even with
    the full cones. kappa ~ 0 and 1 first, then points
    of the bracket in one joint solve per round (each block is feasible, w* = 0
    where kappa is too small); the witness' own largest ratio |f_t| / (mu f_n)
    is then reported (planar), so kappa is attained."""
    w_min = MARGIN_W_RTOL  # w* is of order one (multipliers <= 1)

    def solve(kappas):
        status, sols = solve_blocks([p.squeeze_block(float(k)) for k in kappas])
        if status != LPStatus.OPTIMAL:
            return [None] * len(kappas)
        return [sol[:-1] if sol[-1] > w_min else None for sol in sols]

    ends = solve([KAPPA_FLOOR, 1.0])
    if ends[0] is not None:
        return 0.0, KAPPA_FLOOR, ends[0]
    if ends[1] is None:
        return 1.0, 1.0, None
    large = p.squeeze_block(0.0).size * p.squeeze_block(0.0).rows > LARGE_LP_ENTRIES
    per, rounds = (1, MARGIN_BISECTIONS) if large else (MARGIN_GRID, MARGIN_ROUNDS)
    lo, hi, best = 0.0, 1.0, ends[1]
    for _ in range(rounds):
        ks = lo + (hi - lo) * np.arange(1, per + 1) / (per + 1)
        ys = solve(ks)
        ok = [k for k, y in enumerate(ys) if y is not None]
        if ok:
            first = ok[0]
            lo, hi, best = (float(ks[first - 1]) if first else lo), float(ks[first]), ys[first]
        else:
            lo = float(ks[-1])
    return min(hi, p.friction_ratio(hi, best)), hi, best
