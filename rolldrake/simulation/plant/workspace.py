"""The workspace before a run: the scenario's moves mapped through the grasp's
kinematics to joint paths, and the checks that each finger can follow them
(docs/decisions/workspace-check.md).

The desired trajectory zeta_d(t) is sampled (`motion_samples`), each sample
mapped to object poses p_B (`initial.object_poses`), and each finger's
joint path found by continuation (`finger_path`): the pad stays tangent to
its disc and rolls on it without slip. In the plane both conditions are
holonomic: with the distal frame T = (x, y, theta), pad direction
e = (cos theta, sin theta), outward normal n = (-sin theta, cos theta) and
the disc's centre c, radius r, angle phi,

    n . (c - T) = r                                          (tangent)
    s = (c - T) . e = s_0 - r ((phi - phi_0) - (theta - theta_0))   (rolling)

where s is the contact point's position along the pad and the subscript 0
marks the run's start (the pad tangent at the grasp's contact angle, as
`initial.initial_state` places it). Along the path, per finger: the least
distance to a joint limit, the contact point's position on the pad, and the
singularity measure sigma_min(J_j) / rho_j (J_j the 2 x s Jacobian of the
contact point, the planar D_Fj J_j of eq. 23; rho_j the finger's reach, the
summed distances from joint to joint to the contact point). A failing check
refuses the run (`refusal`, raised by the run as a ScenarioError) unless --force.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rolldrake.analysis.grasp import Grasp
from rolldrake.analysis.motion import selection_matrix
from rolldrake.inputs.errors import InputError
from rolldrake.simulation.plant.hand import Hand, PlanarFinger
from rolldrake.simulation.plant.initial import object_poses

#: Singularity threshold: a finger is near-singular when sigma_min(J_j) / rho_j
#: falls below it (for models/finger.sdf touching at the middle of its pad,
#: 5.4 deg from the stretched posture; docs/decisions/workspace-check.md).
SINGULAR_RATIO = 0.02
#: How a refusal names the run's start, and the samples settling from it to zeta_d(0).
START = "the start (zeta_d(0) + initial_error)"
SETTLING = "initial_error (the run's start, settling to zeta_d(0))"
#: Residual below which a continuation step has converged (m and rad).
PATH_TOL = 1e-11


def _move_times(moves, duration: float, per_move: int) -> np.ndarray:
    ts = [0.0, duration]
    for mv in moves:
        ts += list(np.linspace(mv.start, mv.end, per_move + 1))
        ts.append(mv.end)
    t = np.unique(np.clip(np.array(ts, float), 0.0, duration))
    return t


def motion_samples(grasp: Grasp, zeta, zeta_nominal, moves, duration: float, per_move: int = 20, initial_error=None):
    """(t (K,), p_B (K, 3m)): zeta_d(t) of the moves (minimum jerk from
    zeta_nominal, `zeta_desired`) sampled at 0, `duration` and per_move + 1
    times over each move's start..end (clipped to the run), mapped to object
    poses: sample 0 by `initial.object_poses` (the run's start), the others
    by `rolled_poses` (continuation from the previous sample). With an
    initial_error (I_M, zeta order) the run starts at zeta_d(0) + initial_error:
    the first per_move samples (all at t = 0) go from there to zeta_d(0) in
    a straight line (the settling; the rolling makes the poses reached later
    depend on where the run starts, not on the path of the settling).
    InputError naming the move when the objects cannot be placed."""
    zeta = tuple(zeta)
    t = _move_times(moves, duration, per_move)
    targets = [zeta_desired(zeta_nominal, zeta, moves, tk) for tk in t]
    if initial_error is not None and np.any(np.asarray(initial_error, float) != 0.0):  # exact: no error given
        err = np.asarray(initial_error, float)
        targets = [targets[0] + (1 - a) * err for a in np.linspace(0.0, 1.0, per_move + 1)[:-1]] + targets
        t = np.concatenate([np.zeros(per_move), t])
    p_B = np.empty((t.size, 3 * grasp.m))
    for k, (tk, target) in enumerate(zip(t, targets)):
        try:
            p_B[k] = (
                object_poses(grasp, zeta, target) if k == 0 else rolled_poses(grasp, zeta, target, p_B[k - 1], p_B[0])
            )
        except InputError as e:
            settling = k < t.size - _move_times(moves, duration, per_move).size
            raise InputError(f"{START if k == 0 or settling else move_at(moves, tk)}: {e}") from None
    return t, p_B


def rolled_poses(grasp: Grasp, zeta, target, p_prev, p_ref) -> np.ndarray:
    """p_B with E_B p_B = target, every listed pair of objects touching and
    rolling on each other without slip since the poses p_ref: for discs i, l
    with beta the angle of c_i - c_l,

        |c_i - c_l| = r_i + r_l,  (r_i + r_l) beta - r_i phi_i - r_l phi_l = its value at p_ref

    (the tangential components of the contact velocities agree). Under
    Conditions 1-2 these I_M + 2r equations fix the 3m coordinates that
    `initial.object_poses` leaves free (for Fig. 3(c): phi_B2 turns by
    2 r dbeta / r as right.y rises). Newton's method from p_prev; InputError
    when it does not converge."""
    E_B = selection_matrix(grasp, tuple(zeta))
    p = np.array(p_prev, float)
    pairs = [(oc.i, oc.l, grasp.objects[oc.i].radius, grasp.objects[oc.l].radius) for oc in grasp.object_contacts]

    def beta(q, i, l):
        d = q[3 * i : 3 * i + 2] - q[3 * l : 3 * l + 2]
        return np.arctan2(d[1], d[0])

    for _ in range(50):
        res, J = [E_B @ p - target], [E_B]
        for i, l, ri, rl in pairs:
            d = p[3 * i : 3 * i + 2] - p[3 * l : 3 * l + 2]
            dist = np.linalg.norm(d)
            u, tang = d / dist, np.array([-d[1], d[0]]) / dist**2  # d beta / d c_i
            db = (beta(p, i, l) - beta(p_ref, i, l) + np.pi) % (2 * np.pi) - np.pi
            roll = (ri + rl) * db - ri * (p[3 * i + 2] - p_ref[3 * i + 2]) - rl * (p[3 * l + 2] - p_ref[3 * l + 2])
            rows = np.zeros((2, p.size))
            rows[0, 3 * i : 3 * i + 2], rows[0, 3 * l : 3 * l + 2] = u, -u
            rows[1, 3 * i : 3 * i + 2], rows[1, 3 * l : 3 * l + 2] = (ri + rl) * tang, -(ri + rl) * tang
            rows[1, 3 * i + 2], rows[1, 3 * l + 2] = -ri, -rl
            res.append([dist - ri - rl, roll])
            J.append(rows)
        res = np.concatenate(res)
        if np.abs(res).max() < 1e-13:
            return p
        p = p - np.linalg.lstsq(np.vstack(J), res, rcond=None)[0]
    if np.abs(res).max() < 1e-10:
        return p
    raise InputError("the objects cannot be placed at this zeta while keeping their contacts")


def zeta_desired(zeta0, zeta, moves, t: float) -> np.ndarray:
    """zeta_d(t) = zeta0 + sum over moves of delta * s((t - start) / (end - start)),
    s(x) = 10x^3 - 15x^4 + 6x^5 on [0, 1] (0 before, 1 after): the minimum-jerk
    moves of `builders.minimum_jerk_moves` (the tests hold the two equal)."""
    z = np.array(zeta0, float)
    for mv in moves:
        x = min(max((t - mv.start) / (mv.end - mv.start), 0.0), 1.0)
        z[list(zeta).index(mv.zeta)] += mv.delta * (10 * x**3 - 15 * x**4 + 6 * x**5)
    return z


def move_at(moves, t: float) -> str:
    """'moves[k] (right.y by +0.030 m at t = 0.62 s)': the move under way at t
    (the last one started when none is), or 'the start' before any."""
    active = [k for k, mv in enumerate(moves) if mv.start - 1e-12 <= t <= mv.end + 1e-12]
    started = [k for k, mv in enumerate(moves) if mv.start <= t]
    k = active[-1] if active else (started[-1] if started else None)
    if k is None:
        return f"the start (t = {t:.3g} s)"
    mv = moves[k]
    unit = "rad" if mv.zeta.endswith(".phi") else "m"
    return f"moves[{k}] ({mv.zeta} by {mv.delta:+.3g} {unit} at t = {t:.3g} s)"


def _frame(finger: PlanarFinger, q):
    o, T = finger.chain(q)
    e = np.array([np.cos(T[2]), np.sin(T[2])])
    n = np.array([-e[1], e[0]])
    return o, T, e, n


def start_contact(finger: PlanarFinger, grasp: Grasp, j: int, p_B0, q0):
    """Finger j's posture at the run's start, as `initial.initial_state` puts
    it (pad tangent at c + r u, u the grasp's contact direction, inverse
    kinematics from q0): (q, s_0, theta_0, phi_0). HandError when it has none."""
    fc = grasp.finger_contacts[j]
    i, r = fc.object, grasp.objects[fc.object].radius
    c = p_B0[3 * i : 3 * i + 2]
    q = finger.pad_tangent_ik(c + r * fc.direction, -fc.direction, q0)
    _, T, e, _ = _frame(finger, q)
    return q, float((c - T[:2]) @ e), float(T[2]), float(p_B0[3 * i + 2])


def _residual(finger, q, c, r, phi, s0, theta0, phi0):
    _, T, e, n = _frame(finger, q)
    d = c - T[:2]
    return np.array([n @ d - r, d @ e - s0 + r * ((phi - phi0) - (T[2] - theta0))])


def _jacobian(finger, q, c, r, phi, s0, theta0, phi0):
    """d residual / dq, analytic: joint k turns the distal frame about its origin o_k."""
    o, T, e, n = _frame(finger, q)
    d = c - T[:2]
    J = np.empty((2, finger.s))
    for k in range(finger.s):
        dT = np.array([-(T[1] - o[k, 1]), T[0] - o[k, 0]])  # z x (T - o_k)
        J[0, k] = -e @ d - n @ dT
        J[1, k] = n @ d - e @ dT - r
    return J


def _newton(finger, q, target, steps=30):
    """Newton steps of least norm on the tangent and rolling residuals from
    q; None when they do not converge (no solution near q)."""
    for _ in range(steps):
        res = _residual(finger, q, *target)
        if np.abs(res).max() < PATH_TOL:
            return q
        J = _jacobian(finger, q, *target)
        JJt = J @ J.T
        if np.linalg.cond(JJt) > 1e14:
            return None
        dq = -J.T @ np.linalg.solve(JJt, res)
        if np.abs(dq).max() > 0.5:  # a big jump: another branch, or no solution near here
            dq *= 0.5 / np.abs(dq).max()
        q = q + dq
    return q if np.abs(_residual(finger, q, *target)).max() < 1e-9 else None


def _follow(finger, q, target, q_home, steps=60):
    """The posture at `target` from q (`_newton`). A redundant finger then
    moves along its solutions towards q_home, as the run's self-motion term
    pulls it: null-space steps, each projected back by `_newton`, kept when
    they bring it nearer q_home and halved when not. None when it does not
    converge."""
    q = _newton(finger, q, target)
    if q is None or finger.s <= 2:
        return q
    gain = 0.5
    for _ in range(steps):
        J = _jacobian(finger, q, *target)
        N = np.eye(finger.s) - J.T @ np.linalg.solve(J @ J.T, J)
        dq = gain * N @ (q_home - q)
        if np.abs(dq).max() < 1e-10:
            break
        trial = _newton(finger, q + dq, target)
        if trial is not None and np.linalg.norm(trial - q_home) < np.linalg.norm(q - q_home):
            q, gain = trial, min(1.0, 2 * gain)
        else:
            gain *= 0.5
            if gain < 1e-6:
                break
    return q


def finger_path(finger: PlanarFinger, grasp: Grasp, j: int, p_B, q0) -> np.ndarray:
    """q (K, s): finger j's joint path along the object poses p_B (K, 3m),
    by continuation (each sample starts from the previous solution): sample 0
    as `initial.initial_state` places it (from q0, e.g. the finger's
    `q_nominal`), then the pad tangent to its disc and rolling on it without
    slip (the module's equations). Never raises on limits or the pad's ends
    (the checks decide); rows are NaN from the first sample the finger cannot
    reach (out of reach, or no start posture at all)."""
    p_B = np.atleast_2d(np.asarray(p_B, float))
    q = np.full((p_B.shape[0], finger.s), np.nan)
    q[0], ref = start_posture(finger, grasp, j, p_B[0], q0)
    if ref is None:
        return q
    for k in range(1, p_B.shape[0]):
        nxt = step_posture(finger, grasp, j, ref, q[k - 1], p_B[k], q[0], p_B[k - 1])
        if nxt is None:
            break
        q[k] = nxt
    return q


def start_posture(finger, grasp, j, p_B0, q0):
    """(q, ref): the start posture and the rolling's reference (s_0, theta_0,
    phi_0); (NaN, None) when the finger cannot touch its object at all."""
    i = grasp.finger_contacts[j].object
    try:
        q, s0, theta0, phi0 = start_contact(finger, grasp, j, p_B0, q0)
        return q, (s0, theta0, phi0)
    except InputError:
        q = _free_start(finger, grasp, j, p_B0, q0)
    if np.isnan(q).any():
        return q, None
    _, T, e, _ = _frame(finger, q)
    return q, (float((p_B0[3 * i : 3 * i + 2] - T[:2]) @ e), float(T[2]), float(p_B0[3 * i + 2]))


def step_posture(finger, grasp, j, ref, q_prev, p_Bk, q_home, p_prev=None, depth: int = 6):
    """Finger j's posture at object poses p_Bk, continued from q_prev (at
    poses p_prev); a step that does not converge is halved (up to `depth`
    times, along the straight line from p_prev) before the finger counts as
    out of reach (None)."""
    i = grasp.finger_contacts[j].object
    target = (p_Bk[3 * i : 3 * i + 2], grasp.objects[i].radius, p_Bk[3 * i + 2], *ref)
    q = _follow(finger, np.asarray(q_prev, float), target, q_home)
    if q is not None or p_prev is None or depth == 0:
        return q
    mid = 0.5 * (np.asarray(p_prev) + np.asarray(p_Bk))
    q_mid = step_posture(finger, grasp, j, ref, q_prev, mid, q_home, p_prev, depth - 1)
    return None if q_mid is None else step_posture(finger, grasp, j, ref, q_mid, p_Bk, q_home, mid, depth - 1)


def _free_start(finger, grasp, j, p_B0, q0):
    """The start posture without pad_tangent_ik's refusals (off the pad or
    outside the limits: the checks report them); NaN when out of reach."""
    fc = grasp.finger_contacts[j]
    i, r = fc.object, grasp.objects[fc.object].radius
    c = p_B0[3 * i : 3 * i + 2]
    q = np.array(q0, float)
    for _ in range(200):
        res = finger.pad_residual(q, c + r * fc.direction, -fc.direction)
        if np.abs(res).max() < 1e-12:
            return q
        J = np.empty((2, finger.s))
        for k in range(finger.s):
            dq = np.zeros(finger.s)
            dq[k] = 1e-7
            J[:, k] = (
                finger.pad_residual(q + dq, c + r * fc.direction, -fc.direction)
                - finger.pad_residual(q - dq, c + r * fc.direction, -fc.direction)
            ) / 2e-7
        q = q - J.T @ np.linalg.solve(J @ J.T + 1e-9 * np.eye(2), res)
    return np.full(finger.s, np.nan)


def pad_position(finger: PlanarFinger, grasp: Grasp, j: int, p_B, q) -> np.ndarray:
    """s (K,): the contact point's position along the pad (distal x), m."""
    i = grasp.finger_contacts[j].object
    out = np.full(len(q), np.nan)
    for k, qk in enumerate(q):
        if not np.isnan(qk).any():
            _, T, e, _ = _frame(finger, qk)
            out[k] = (p_B[k, 3 * i : 3 * i + 2] - T[:2]) @ e
    return out


def singularity(finger: PlanarFinger, grasp: Grasp, j: int, p_B, q) -> np.ndarray:
    """sigma_min(J_j) / rho_j (K,): J_j = [z x (P_j - o_k)]_k the contact
    point's Jacobian (eq. 23's D_Fj J_j in the plane), rho_j the summed
    distances o_1 -> o_2 -> ... -> o_s -> P_j (the finger's reach)."""
    fc = grasp.finger_contacts[j]
    i, r = fc.object, grasp.objects[fc.object].radius
    out = np.full(len(q), np.nan)
    for k, qk in enumerate(q):
        if np.isnan(qk).any():
            continue
        o, T, e, n = _frame(finger, qk)
        P = p_B[k, 3 * i : 3 * i + 2] - r * n
        J = np.stack([-(P[1] - o[:, 1]), P[0] - o[:, 0]])
        rho = np.linalg.norm(np.diff(np.vstack([o, P]), axis=0), axis=1).sum()
        out[k] = np.linalg.svd(J, compute_uv=False)[-1] / rho
    return out


@dataclass
class FingerWorkspace:
    """One finger along the motion: its path and the three measures per sample."""

    name: str
    q: np.ndarray  # (K, s) rad, NaN once out of reach
    margin: np.ndarray  # (K, s) rad to the nearer limit of each joint (negative: past it)
    s: np.ndarray  # (K,) m along the pad
    singular: np.ndarray  # (K,) sigma_min(J_j) / rho_j
    joints: tuple[str, ...]
    pad: tuple[float, float] | None
    q_lower: np.ndarray
    q_upper: np.ndarray
    # (k, alpha, measure): the finger is lost between samples k-1 and k, at alpha of the way (bisection),
    # sigma_min(J_j) / rho_j at its last reachable pose
    edge: tuple[int, float, float] | None = None

    def failure(self, k: int) -> str | None:
        """Why sample k cannot be made ('joint j2 reaches its upper limit
        (120 deg)', 'the contact point runs off the pad ...', 'near-singular
        ...', 'out of reach'), or None."""
        if np.isnan(self.q[k]).any():
            last = f", sigma_min(J)/reach {self.edge[2]:.2g} at its last reachable pose" if self.edge else ""
            return f"out of reach (the pad cannot stay tangent to its object and roll on it any further{last})"
        for a in range(self.q.shape[1]):
            if self.q[k, a] > self.q_upper[a] + 1e-9:
                return f"joint {self.joints[a]} reaches its upper limit ({np.degrees(self.q_upper[a]):.1f} deg)"
            if self.q[k, a] < self.q_lower[a] - 1e-9:
                return f"joint {self.joints[a]} reaches its lower limit ({np.degrees(self.q_lower[a]):.1f} deg)"
        if self.pad is not None and not (self.pad[0] - 1e-9 <= self.s[k] <= self.pad[1] + 1e-9):
            end = "upper" if self.s[k] > self.pad[1] else "lower"
            return (
                f"the contact point runs off the pad ({self.s[k]:.4f} m along it, past its {end} end; pad "
                f"{self.pad[0]:.4f}..{self.pad[1]:.4f} m)"
            )
        if self.singular[k] < SINGULAR_RATIO:
            return f"near-singular (sigma_min(J)/reach {self.singular[k]:.3g} < {SINGULAR_RATIO:g})"
        return None

    def limit_kind(self, k: int) -> str:
        """A short name of sample k's failure: 'joint j2', 'pad end', 'singular', 'out of reach'."""
        why = self.failure(k) or ""
        if why.startswith("joint"):
            return f"finger {self.name} {why.split(' reaches')[0]}"
        if "pad" in why and "off" in why:
            return f"finger {self.name} pad end"
        if why.startswith("near-singular"):
            return f"finger {self.name} singular"
        return f"finger {self.name} out of reach"


@dataclass
class WorkspaceReport:
    """Per finger along the motion (t, p_B): path and measures; `first_failure`."""

    t: np.ndarray
    p_B: np.ndarray
    fingers: list[FingerWorkspace] = field(default_factory=list)
    settle: int = 0  # the first samples: from zeta_d(0) + initial_error to zeta_d(0)

    def first_failure(self) -> tuple[int, FingerWorkspace, str] | None:
        """(sample, finger, why) of the earliest failing sample, or None."""
        for k in range(self.t.size):
            for f in self.fingers:
                why = f.failure(k)
                if why:
                    return k, f, why
        return None

    def summary(self) -> dict:
        """Per finger: least joint margin [rad], pad travel [m], least singularity measure."""
        return {
            f.name: {
                "min_joint_margin": float(np.nanmin(f.margin)) if np.isfinite(f.margin).any() else None,
                "pad_s": [float(np.nanmin(f.s)), float(np.nanmax(f.s))] if np.isfinite(f.s).any() else None,
                "pad": list(f.pad) if f.pad is not None else None,
                "min_singularity": float(np.nanmin(f.singular)) if np.isfinite(f.singular).any() else None,
            }
            for f in self.fingers
        }


def measure(hand: Hand, grasp: Grasp, t, p_B, q0s=None) -> WorkspaceReport:
    """The report along given samples (t, p_B); q0s: each finger's start guess (q_nominal)."""
    rep = WorkspaceReport(np.asarray(t, float), p_B)
    for j, f in enumerate(hand.fingers):
        q = finger_path(f, grasp, j, p_B, f.q_nominal if q0s is None else q0s[j])
        rep.fingers.append(finger_report(f, grasp, j, p_B, q))
        lost = np.flatnonzero(np.isnan(q).any(axis=1))
        if lost.size and lost[0] > 0:
            rep.fingers[-1].edge = _edge(f, grasp, j, p_B, q, int(lost[0]))
    return rep


def _edge(f, grasp, j, p_B, q, k, halvings: int = 12):
    """(k, alpha, measure): how far along the straight line from p_B[k-1] to
    p_B[k] finger j can still follow (bisection), and its singularity
    measure there (small: the path runs into a singular posture)."""
    _, ref = start_posture(f, grasp, j, p_B[0], q[0])
    lo, hi, q_lo = 0.0, 1.0, q[k - 1]
    for _ in range(halvings):
        mid = 0.5 * (lo + hi)
        qm = step_posture(f, grasp, j, ref, q_lo, p_B[k - 1] + mid * (p_B[k] - p_B[k - 1]), q[0])
        if qm is None:
            hi = mid
        else:
            lo, q_lo = mid, qm
    p = p_B[k - 1] + lo * (p_B[k] - p_B[k - 1])
    return k, lo, float(singularity(f, grasp, j, p[None], q_lo[None])[0])


def finger_report(f, grasp, j, p_B, q) -> FingerWorkspace:
    with np.errstate(invalid="ignore"):
        margin = np.minimum(q - f.q_lower, f.q_upper - q)
    return FingerWorkspace(
        f.name,
        q,
        margin,
        pad_position(f, grasp, j, p_B, q),
        singularity(f, grasp, j, p_B, q),
        f.joints,
        f.pad,
        f.q_lower,
        f.q_upper,
    )


def check_workspace(
    hand: Hand, grasp: Grasp, zeta, zeta_nominal, moves, duration: float, initial_error=None
) -> WorkspaceReport:
    """Every finger along the scenario's whole motion (`motion_samples`, from
    zeta_d(0) + initial_error when given; `finger_path`): joint-limit
    margins, the contact point on the pad, the singularity measure.
    InputError naming the move when the objects cannot be placed; otherwise
    the report (its `first_failure` says whether the motion can be made)."""
    per_move = 20
    t, p_B = motion_samples(grasp, zeta, zeta_nominal, moves, duration, per_move, initial_error)
    rep = measure(hand, grasp, t, p_B)
    rep.settle = t.size - _move_times(moves, duration, per_move).size
    return rep


def refusal(rep: WorkspaceReport, moves) -> str | None:
    """One line naming the move, the finger and the limit of the report's
    first failing sample ('moves[1] (right.y by +0.03 m at t = 0.62 s):
    finger f2: joint j2 reaches its upper limit (120.0 deg)'), or None."""
    bad = rep.first_failure()
    if bad is None:
        return None
    k, f, why = bad
    t = rep.t[k]
    if f.edge is not None and f.edge[0] == k:  # lost between two samples: when, as far as the bisection says
        t = rep.t[k - 1] + f.edge[1] * (rep.t[k] - rep.t[k - 1])
    where = START if k == 0 else SETTLING if k < rep.settle else move_at(moves, t)
    return f"{where}: finger {f.name}: {why}"
