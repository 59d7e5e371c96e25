"""The plant's dynamics for the eq. 25 controller, compiled for planar hands:

    M(q) v_dot + C(q, v) v = tau_g(q) + tau            (Drake's convention)

for planar serial fingers (revolute joints about z from bases welded to the
world) and discs on PlanarJoints, without a plant Context. Each moving rigid
group i (the bodies welded to a joint's child body) is a planar body with mass
m_i, centre of mass c_i and rotational inertia I_i about z at c_i:

    M     = sum_i m_i J_ci^T J_ci + I_i J_wi^T J_wi
    C v   = sum_i m_i J_ci^T a_ci(q, v, v_dot = 0)
    tau_g = sum_i m_i J_ci^T g_xy

(J_ci: 2 x n_v Jacobian of c_i's world position, J_wi: 1 x n_v of the group's
angle, g_xy the plant's gravity in the plane; a gravity z component does no
work on z joints). The inertias and frames come from the plant once
(`PlanarDynamics`), which then checks the result against
`CalcMassMatrix`, `CalcBiasTerm` and `CalcGravityGeneralizedForces` and raises
HandError when they disagree (docs/decisions/compiled-dynamics.md, "Compiled plant dynamics
for the controller"). `make_dynamics` uses the plant's own calls instead for a
hand the compiled model does not cover.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.multibody.tree import PlanarJoint, RevoluteJoint

from rolldrake.simulation.plant.hand import Hand, HandError, planar

#: Relative disagreement with the plant's three calls that the construction check accepts.
CHECK_RTOL = 1e-9

REVOLUTE, PLANAR = 0, 1


@njit(cache=True, error_model="numpy")
def planar_dynamics(x, nq, ints, floats, g):
    """[M; C v; tau_g] ((n_v + 2) x n_v) at state x = [q, v], in the
    plant's velocity order (one array: each returned array adds about a
    microsecond to a numba call).

    Groups i in topological order, ints[i] = (parent, kind, qi, vi, nd,
    cols[0 .. nd-1]), floats[i] = (X_PF (3), mass, com (2), I_c, mass_g,
    com_g (2)). parent[i] (-1: the world) carries joint i's frame F_i at
    X_PF[i] = (x, y, angle) in the parent's moving frame M_p; kind REVOLUTE:
    M_i = F_i Rz(q[qi]); PLANAR (Drake's PlanarJoint, a disc; its parent
    must be the world): M_i = F_i T(q[qi], q[qi+1]) Rz(q[qi+2]), v =
    (x_dot, y_dot, theta_dot) in F_i. cols: the nd velocities group i's
    motion depends on (the parent's cols, then its own); com is c_i in M_i;
    mass_g, com_g the same for the bodies gravity acts on. A point P of
    group i: v_P = v_Mi + w_i perp(r), bias acceleration a_P = a_Mi - w_i^2 r
    (r = P - M_i; planar angular accelerations have no bias). Positions do
    not enter (translation invariance), only the angles th_i."""
    L, D = ints.shape[0], ints.shape[1] - 5
    nv = x.size - nq
    q, v = x[:nq], x[nq:]
    th = np.empty(L)
    w = np.empty(L)
    ab = np.empty((L, 2))
    Jw = np.zeros((L, D))  # d(angle)/dv[cols]
    Jp = np.zeros((L, 2, D))  # d(M_i origin)/dv[cols]
    out = np.zeros((nv + 2, nv))
    for i in range(L):
        a, n = ints[i, 0], ints[i, 4]
        cols = ints[i, 5:]
        if a < 0:
            thF, abx, aby, na = floats[i, 2], 0.0, 0.0, 0
        else:  # F_i fixed on the parent at r = R(th_a) X_PF[i, :2]
            c, s = np.cos(th[a]), np.sin(th[a])
            rx, ry = c * floats[i, 0] - s * floats[i, 1], s * floats[i, 0] + c * floats[i, 1]
            thF, wF, na = th[a] + floats[i, 2], w[a], ints[a, 4]
            abx, aby = ab[a, 0] - wF * wF * rx, ab[a, 1] - wF * wF * ry
            for d in range(na):
                Jw[i, d] = Jw[a, d]
                Jp[i, 0, d] = Jp[a, 0, d] - ry * Jw[a, d]
                Jp[i, 1, d] = Jp[a, 1, d] + rx * Jw[a, d]
        if ints[i, 1] == REVOLUTE:
            th[i] = thF + q[ints[i, 2]]
            Jw[i, na] = 1.0
        else:
            c, s = np.cos(thF), np.sin(thF)
            th[i] = thF + q[ints[i, 2] + 2]
            Jp[i, 0, 0], Jp[i, 1, 0], Jp[i, 0, 1], Jp[i, 1, 1] = c, s, -s, c
            Jw[i, 2] = 1.0
        ab[i, 0], ab[i, 1] = abx, aby
        wi = 0.0
        for d in range(n):
            wi += Jw[i, d] * v[cols[d]]
        w[i] = wi
        # centre of mass c_i at r from M_i
        c, s = np.cos(th[i]), np.sin(th[i])
        rx, ry = c * floats[i, 4] - s * floats[i, 5], s * floats[i, 4] + c * floats[i, 5]
        acx, acy = abx - wi * wi * rx, aby - wi * wi * ry
        m, Ii = floats[i, 3], floats[i, 6]
        for d in range(n):
            jd0 = Jp[i, 0, d] - ry * Jw[i, d]
            jd1 = Jp[i, 1, d] + rx * Jw[i, d]
            out[nv, cols[d]] += m * (jd0 * acx + jd1 * acy)
            for e in range(n):
                je0 = Jp[i, 0, e] - ry * Jw[i, e]
                je1 = Jp[i, 1, e] + rx * Jw[i, e]
                out[cols[d], cols[e]] += m * (jd0 * je0 + jd1 * je1) + Ii * Jw[i, d] * Jw[i, e]
        # gravity on the bodies it acts on: J_P^T g = Jp^T g + Jw^T (perp(r) . g)
        mg = floats[i, 7]
        if mg != 0.0:
            rx, ry = c * floats[i, 8] - s * floats[i, 9], s * floats[i, 8] + c * floats[i, 9]
            mom = -ry * g[0] + rx * g[1]
            for d in range(n):
                out[nv + 1, cols[d]] += mg * (Jp[i, 0, d] * g[0] + Jp[i, 1, d] * g[1] + Jw[i, d] * mom)
    return out


@dataclass(frozen=True)
class PlanarGroups:
    """The arguments of `planar_dynamics` after x, nq, nv (one row per group)."""

    names: tuple[str, ...]  # the joint of each group
    parent: np.ndarray
    kind: np.ndarray
    qi: np.ndarray
    vi: np.ndarray
    X_PF: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    I_c: np.ndarray
    mass_g: np.ndarray
    com_g: np.ndarray
    g: np.ndarray

    def packed(self):
        """(ints, floats, g) for `planar_dynamics`."""
        L = self.parent.size
        cols = [[] for _ in range(L)]
        for i in range(L):
            own = [self.vi[i]] if self.kind[i] == REVOLUTE else [self.vi[i] + k for k in range(3)]
            cols[i] = (cols[self.parent[i]] if self.parent[i] >= 0 else []) + own
        D = max(len(c) for c in cols)
        table = np.zeros((L, D), np.int64)
        for i, c in enumerate(cols):
            table[i, : len(c)] = c
        nd = [len(c) for c in cols]
        ints = np.ascontiguousarray(np.column_stack([self.parent, self.kind, self.qi, self.vi, nd, table]), np.int64)
        floats = np.ascontiguousarray(
            np.column_stack([self.X_PF, self.mass, self.com, self.I_c, self.mass_g, self.com_g]), float
        )
        return ints, floats, np.ascontiguousarray(self.g, float)


def _inertia(plant, ctx, frame, bodies):
    """(m, c (2,), I_zz about c) of the bodies welded to each other, in `frame`."""
    if not bodies:
        return 0.0, np.zeros(2), 0.0
    S = plant.CalcSpatialInertia(ctx, frame, [b.index() for b in bodies])
    m = S.get_mass()
    c = S.get_com()
    Izz = S.CalcRotationalInertia().CopyToFullMatrix3()[2, 2]  # about frame's origin
    return m, c[:2].copy(), Izz - m * (c[0] ** 2 + c[1] ** 2)


def extract_groups(plant, hand: Hand, name: str) -> PlanarGroups:
    """The planar rigid groups of the finalized plant in the Hand's chain
    model: finger joint k's group is every body welded to its child body, in
    joint k's moving frame M_k (F_1 at `base`, F_{k+1} at links[k] in M_k);
    a disc's group is its PlanarJoint's child in that joint's M frame."""
    ctx = plant.CreateDefaultContext()
    field = plant.gravity_field()
    by_v = {}
    for jx in plant.GetJointIndices():
        j = plant.get_joint(jx)
        if j.num_velocities() > 0:
            by_v[j.velocity_start()] = j
    rows = []

    def group(joint, kind, parent, X_PF):
        bodies = plant.GetBodiesWeldedTo(joint.child_body())
        frame = joint.frame_on_child()
        m, c, I = _inertia(plant, ctx, frame, bodies)
        mg, cg, _ = _inertia(plant, ctx, frame, [b for b in bodies if field.is_enabled(b.model_instance())])
        rows.append((joint.name(), parent, kind, joint.position_start(), joint.velocity_start(), X_PF, m, c, I, mg, cg))

    for f in hand.fingers:
        for k in range(f.s):
            j = by_v.get(int(f.v[k]))
            if not isinstance(j, RevoluteJoint):
                raise HandError(f"hand {name}: finger {f.name}: velocity {int(f.v[k])} is not a revolute joint's")
            group(j, REVOLUTE, -1 if k == 0 else len(rows) - 1, f.base if k == 0 else f.links[k - 1])
    for o in hand.objects:
        j = by_v.get(int(o.v))
        if not isinstance(j, PlanarJoint) or j.child_body().index() != o.body.index():
            raise HandError(f"hand {name}: object {o.name}: its body must move on a PlanarJoint")
        X_PF = planar(plant.CalcRelativeTransform(ctx, plant.world_frame(), j.frame_on_parent()))
        welded = {int(b.index()) for b in plant.GetBodiesWeldedTo(plant.world_body())}
        if X_PF is None or int(j.parent_body().index()) not in welded:
            raise HandError(
                f"hand {name}: object {o.name}: its PlanarJoint must hang from the world "
                "(or a body welded to it) in the world x-y plane"
            )
        group(j, PLANAR, -1, X_PF)
    covered = {v for r in rows for v in range(r[4], r[4] + (3 if r[2] == PLANAR else 1))}
    for v in range(plant.num_velocities()):
        if v not in covered:
            j = by_v.get(v) or next(j for s, j in by_v.items() if s <= v < s + j.num_velocities())
            raise HandError(
                f"hand {name}: joint {j.name()} (velocity {v}) is neither a finger joint nor an object's PlanarJoint"
            )
    col = list(zip(*rows))
    return PlanarGroups(
        names=tuple(col[0]),
        parent=np.array(col[1], np.int64),
        kind=np.array(col[2], np.int64),
        qi=np.array(col[3], np.int64),
        vi=np.array(col[4], np.int64),
        X_PF=np.array(col[5], float).reshape(-1, 3),
        mass=np.array(col[6], float),
        com=np.array(col[7], float).reshape(-1, 2),
        I_c=np.array(col[8], float),
        mass_g=np.array(col[9], float),
        com_g=np.array(col[10], float).reshape(-1, 2),
        g=np.asarray(field.gravity_vector(), float)[:2].copy(),
    )


class PlanarDynamics:
    """x -> (M, C v, tau_g) of the plant (as `RollingController._dynamics`),
    compiled; checked against the plant's CalcMassMatrix, CalcBiasTerm and
    CalcGravityGeneralizedForces at seeded random states on construction."""

    def __init__(
        self, plant, hand: Hand, name: str | None = None, groups: PlanarGroups | None = None, check_states: int = 4
    ):
        self.name = name or "with fingers " + ", ".join(f.name for f in hand.fingers)
        self.groups = extract_groups(plant, hand, self.name) if groups is None else groups
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._ints, self._floats, self._g = self.groups.packed()
        self.check(plant, hand, check_states)

    def __call__(self, x):
        """(M, C v, tau_g) at x = [q, v] (contiguous row views of one array)."""
        out = self.stacked(x)
        nv = self._nv
        return out[:nv], out[nv], out[nv + 1]

    def stacked(self, x):
        """[M; C v; tau_g] ((n_v + 2) x n_v) at x = [q, v]: the kernels' `dyn`."""
        return planar_dynamics(x, self._nq, self._ints, self._floats, self._g)

    def check(self, plant, hand: Hand, states: int = 4, seed: int = 0) -> None:
        """Raise HandError (one line) unless M, C v and tau_g agree with the
        plant's to CHECK_RTOL (`relative_error`) at `states` random
        states: joint angles within limits, v ~ N(0, 3^2)."""
        ctx = plant.CreateDefaultContext()
        for x in random_states(plant, hand, np.random.default_rng(seed), states, 3.0):
            plant.SetPositionsAndVelocities(ctx, x)
            want = (plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx), plant.CalcGravityGeneralizedForces(ctx))
            got = self(x)
            for term, a, b in zip(
                ("M (CalcMassMatrix)", "C v (CalcBiasTerm)", "tau_g (CalcGravityGeneralizedForces)"), got, want
            ):
                err = relative_error(a, b, want[0])
                if not err <= CHECK_RTOL:
                    raise HandError(
                        f"hand {self.name}: the compiled planar dynamics disagree with the plant's {term} "
                        f"(relative error {err:.2g}): not planar serial chains about z on welded bases and discs "
                        "on PlanarJoints, or an inertia the model lacks (rotor inertia?)"
                    )


def relative_error(a, b, M) -> float:
    """max |a - b| over max |b| after scaling by d = diag(M)^-1/2 (a, b:
    d (.) d for matrices, d (.) for vectors), so that a light finger's entries
    count as much as a heavy disc's; the absolute scaled error when b is 0."""
    diag = np.diag(M)
    d = 1.0 / np.sqrt(np.where(diag > 0, diag, max(diag.max(initial=0.0), 1e-300)))
    a, b = np.asarray(a), np.asarray(b)
    if b.ndim == 2:
        a, b = d[:, None] * a * d, d[:, None] * b * d
    else:
        a, b = d * a, d * b
    scale = float(np.abs(b).max(initial=0.0))
    return float(np.abs(a - b).max(initial=0.0)) / (scale if scale > 0 else 1.0)


def random_states(plant, hand: Hand, rng, count: int, v_scale: float) -> list[np.ndarray]:
    """Random states: finger angles uniform within the joint limits (+-pi where
    none), disc poses around their default ones, v ~ N(0, v_scale^2)."""
    q0 = plant.GetPositions(plant.CreateDefaultContext())
    out = []
    for _ in range(count):
        q = q0 + rng.uniform(-0.1, 0.1, q0.size)
        for f in hand.fingers:
            lo, hi = np.maximum(f.q_lower, -np.pi), np.minimum(f.q_upper, np.pi)
            q[f.q] = rng.uniform(lo, hi)
        for o in hand.objects:
            q[o.q + 2] = rng.uniform(-np.pi, np.pi)
        out.append(np.concatenate([q, rng.normal(0.0, v_scale, plant.num_velocities())]))
    return out


class PlantDynamics:
    """x -> (M, C v, tau_g) from the plant's own calls on a scratch Context
    (CalcMassMatrix, CalcBiasTerm, CalcGravityGeneralizedForces): any hand;
    `stacked(x)` as `PlanarDynamics.stacked`."""

    def __init__(self, plant, reason: str = ""):
        self._plant, self._ctx, self.reason = plant, plant.CreateDefaultContext(), reason

    def __call__(self, x):
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        return plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx), plant.CalcGravityGeneralizedForces(ctx)

    def stacked(self, x):
        """[M; C v; tau_g] ((n_v + 2) x n_v) at x = [q, v]: the kernels' `dyn`."""
        return np.vstack(self(x))


def make_dynamics(plant, hand: Hand):
    """The controller's M, C v, tau_g: compiled (`PlanarDynamics`) when its
    construction check passes, else the plant's own calls (`PlantDynamics`,
    slower, same numbers), e.g. for rotor inertia or a joint outside the
    fingers and discs; the reason is kept as `.reason`."""
    try:
        return PlanarDynamics(plant, hand)
    except HandError as e:
        return PlantDynamics(plant, reason=str(e))
