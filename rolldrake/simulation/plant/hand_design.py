"""Hand design by optimisation: for a planar grasp and `joints` joints per
finger, each finger's base, link lengths, pad (its length and where the
contact sits on it) and nominal posture, chosen jointly for all fingers
(docs/decisions/hand-design.md).

A candidate finger is built backwards from its contact P (n: the pad's
outward normal, pointing into the object; e: the pad's direction, the
tangent). The distal link is a short pad on the tangent plus a thin stem
along the contact normal: the distal joint sits `stem` behind the contact
(a T-shaped fingertip), the pad reaches the contact's travel along it plus
1 or 2 `pad_margin` on either side (PAD_REACH). The proximal links, all of one length l, run
back from the distal joint, link k turned by dev_k from -n. The candidates
are every l in `link_lengths`, every stem in `stem_lengths`, every dev in
`approach_deg` for the last two proximal links (earlier ones continue the
third-from-last's direction).

Over the motion samples (objects at p_B(t), each finger's posture q(t)
from `workspace.finger_path`) a candidate is scored by the worst of these
ratios, each 1 at its requirement:

- clearance: least gap between any link (capsules of the links' widths; the
  pad as the capsule round its collision box) and any object (the pad not
  with its own object), any link of the same finger not joined to it, or
  any link of another finger, over `clearance` x the smallest radius;
- conditioning: sigma_min(J_F) / reach over `min_sigma` (J_F of eq. 22,
  the 2 x s Jacobian of the contact point on the distal link; the reach is
  the summed distances joint to joint to the contact point, as the
  workspace check measures it, `workspace.singularity`);
- joint limits: (LIMIT_SPAN - max |q - q_nominal|) / (LIMIT_SPAN / 2) (the
  limits are q_nominal +- LIMIT_SPAN; 1 when a joint travels half of it);
- pad: the contact's least distance from the pad's ends beyond its travel
  over `pad_margin` (1 or 2 for a candidate: a longer pad scores higher).

The hand's score is the worst finger's (its own ratios and its clearance to
the others). Search: greedy (fingers in order of fewest feasible
candidates, each taking its best candidate given those already placed),
then coordinate ascent (each finger in turn re-takes its best candidate
given all the others) until no finger changes, from two orders. A hand with
score >= 1 is accepted; otherwise HandError names the worst finger and what
binds it.
"""

import itertools
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from rolldrake.analysis.grasp import Grasp
from rolldrake.simulation.plant.geometry import unit
from rolldrake.simulation.plant.hand import PlanarFinger

#: Widths as fractions of the radius of the finger's object (`FingerDesign.scale`):
#: the links, the pad's visual strip, the pad's collision box behind its
#: surface (a disc presses in by millimetres under SAP; a thin box could be
#: passed through), the bodies' thickness along z.
LINK_WIDTH, PAD_WIDTH, PAD_DEPTH, THICKNESS = 0.08, 0.08, 0.1, 0.2
#: The pad's reach beyond the contact's travel on its two sides, in pad margins: the candidates.
PAD_REACH = ((3.0, 3.0), (1.0, 3.0), (3.0, 1.0), (1.0, 1.0))
#: Joint limits: nominal +- this [rad].
LIMIT_SPAN = np.pi / 2
LINK_COLOR = [0.55, 0.55, 0.6, 1.0]
PAD_COLOR = [0.85, 0.45, 0.1, 1.0]


@dataclass
class GeneratedHand:
    """Scenario field `generated_hand`: the hand designed when no hand file is given."""

    joints: int = 2
    link_mass: float = 0.01  # kg per link (Section VIII-B)
    clearance: float = 0.05  # least gap over the motion, as a fraction of the smallest radius
    # candidate proximal link lengths, fractions of the radius of the finger's object
    link_lengths: list[float] = field(default_factory=lambda: [1.0, 1.5])
    # candidate distances of the distal joint behind the contact, fractions of the radius
    stem_lengths: list[float] = field(default_factory=lambda: [0.4, 0.7, 1.0, 1.5])
    # candidate directions of each proximal link from the contact normal [deg]
    approach_deg: list[float] = field(default_factory=lambda: [-60.0, 60.0, -30.0, 30.0, -80.0, 80.0])
    # the pad reaches at least this fraction of the radius beyond the contact's travel along it, on each side
    # (the candidates: 1 or 2 of these on either side)
    pad_margin: float = 0.05
    min_sigma: float = 0.05  # least sigma_min(J_F) / reach over the motion (workspace.singularity's measure)
    # the motion designed for when the scenario has no moves: every zeta component +- these
    envelope_position: float = 0.002  # m
    envelope_angle: float = 0.02  # rad


@dataclass(frozen=True)
class FingerDesign:
    """One designed finger at its nominal posture: joint origins o (s x 2),
    the angle of each joint's moving frame a (s), nominal joint angles q,
    proximal link lengths (s - 1), the stem (the distal joint that far behind
    the contact), the pad (distal frame at pad_origin, angle pad_angle; the
    pad from x = 0 to pad_length, the contact at x = contact), and the scale
    (radius of the finger's object) that sets the widths."""

    name: str
    o: np.ndarray
    a: np.ndarray
    q: np.ndarray
    lengths: np.ndarray
    stem: float
    pad_length: float
    contact: float
    pad_origin: np.ndarray
    pad_angle: float
    scale: float

    @property
    def link_width(self) -> float:
        return LINK_WIDTH * self.scale

    @property
    def pad_width(self) -> float:
        return PAD_WIDTH * self.scale

    @property
    def pad_depth(self) -> float:
        return PAD_DEPTH * self.scale

    @property
    def thickness(self) -> float:
        return THICKNESS * self.scale

    def planar_finger(self) -> PlanarFinger:
        """The finger's kinematics as `hand.describe_finger` reads it from the plant."""
        s = len(self.q)
        links = [np.array([length, 0.0, 0.0]) for length in self.lengths]
        # the distal joint's frame: at (contact, -stem) in the pad frame, x along the stem towards the pad
        links.append(np.array([self.stem, self.contact, -np.pi / 2]))
        return PlanarFinger(
            name=self.name,
            joints=tuple(f"j{k + 1}" for k in range(s)),
            q=np.arange(s),
            v=np.arange(s),
            base=np.array([*self.o[0], self.a[0] - self.q[0]]),
            links=np.array(links),
            distal=None,
            pad=(0.0, self.pad_length),
            q_lower=self.q - LIMIT_SPAN,
            q_upper=self.q + LIMIT_SPAN,
        )

    def capsules(self, o=None, pad=None) -> np.ndarray:
        """(s + 1, 2, 2) ends of each link's capsule (the proximal links, the
        stem, the pad's along the middle of its collision box) at joint
        origins o and distal frame pad = (x, y, angle) (the nominal posture
        when not given); half widths in `half_widths`."""
        o = self.o if o is None else o
        pad = np.array([*self.pad_origin, self.pad_angle]) if pad is None else pad
        return capsule_ends(o, pad, self.contact, self.stem, self.pad_length, self.pad_depth)

    def half_widths(self) -> np.ndarray:
        s = len(self.q)
        return np.array([0.5 * self.link_width] * s + [0.5 * self.pad_depth])

    def bodies(self) -> np.ndarray:
        """The link each capsule belongs to (the stem and the pad are the distal link)."""
        s = len(self.q)
        return np.array([*range(s), s - 1])


def capsule_ends(o, pad, contact, stem, pad_length, pad_depth) -> np.ndarray:
    """Capsule ends (..., s + 1, 2, 2) from joint origins o (..., s, 2) and distal frames pad (..., 3)."""
    e = np.stack([np.cos(pad[..., 2]), np.sin(pad[..., 2])], -1)
    n = np.stack([-e[..., 1], e[..., 0]], -1)  # the pad's +y, into the object
    a = pad[..., :2] - 0.5 * pad_depth * n
    pad_caps = np.stack([a, a + pad_length * e], -2)[..., None, :, :]
    joint = o[..., -1, :]
    stem_end = joint + max(stem - pad_depth, 0.0) * n  # up to the back of the pad's box
    stem_caps = np.stack([joint, stem_end], -2)[..., None, :, :]
    links = np.stack([o[..., :-1, :], o[..., 1:, :]], -2)
    return np.concatenate([links, stem_caps, pad_caps], -3)


def point_seg(p, a, b):
    """Distance of points p from segments a-b (broadcast over leading axes)."""
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - a - t[..., None] * ab, axis=-1)


def seg_seg(a, b, c, d):
    """Distance between segments a-b and c-d (broadcast; 0 where they cross)."""

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d1, d2 = cross(b - a, c - a), cross(b - a, d - a)
    d3, d4 = cross(d - c, a - c), cross(d - c, b - c)
    ends = np.minimum(
        np.minimum(point_seg(a, c, d), point_seg(b, c, d)), np.minimum(point_seg(c, a, b), point_seg(d, a, b))
    )
    return np.where((d1 * d2 < 0) & (d3 * d4 < 0), 0.0, ends)


def wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def finger_design(name, P, n, lengths, deviations, stem, below, above, scale) -> FingerDesign:
    """The finger whose pad touches P (outward pad normal n, into the object),
    reaching `below` and `above` from P along the pad, the distal joint
    `stem` behind P; proximal link k of length lengths[k] at deviations[k]
    [rad] from n (0: pointing at the object)."""
    n = np.asarray(n, float)
    e = np.array([n[1], -n[0]])  # pad direction: its +y is n
    psi = float(np.arctan2(e[1], e[0]))
    s = len(lengths) + 1
    o, a = np.empty((s, 2)), np.empty(s)
    o[-1] = P - stem * n
    alpha = float(np.arctan2(n[1], n[0]))
    a[-1] = alpha  # the distal joint's frame points along the stem, at the object
    for k in range(s - 2, -1, -1):
        a[k] = alpha + deviations[k]
        o[k] = o[k + 1] - lengths[k] * unit(a[k])
    q = np.zeros(s)
    q[1:] = wrap(a[1:] - a[:-1])
    a = a[0] + np.concatenate([[0.0], np.cumsum(q[1:])])
    return FingerDesign(
        name, o, a, q, np.asarray(lengths, float), stem, below + above, below, P - below * e, psi, scale
    )


def bent_finger(name, P, n, length, pad_length, joints, bend, mirror):
    """The fixed shape the shipped hand files were made with (scripts/hand_fig3c_poses.py,
    scripts/hand_sec9_poses.py, and the generated hands before hand-design.md):
    links of one length, the distal joint at an end of the pad (its far end
    when mirror) whose middle touches P, each joint after the first bending by
    bend / (joints - 1) [deg] behind the pad. (name, o, a, q) only."""
    e = np.array([n[1], -n[0]])
    psi = np.arctan2(e[1], e[0])
    pad_origin = P - 0.5 * pad_length * e
    o, a, q = np.empty((joints, 2)), np.empty(joints), np.zeros(joints)
    beta = np.radians(bend) / (joints - 1)
    o[-1] = pad_origin + (pad_length * e if mirror else 0.0)
    a[-1] = psi + (np.pi if mirror else 0.0)
    for k in range(joints - 1, 0, -1):
        q[k] = beta if mirror else -beta
        a[k - 1] = a[k] - q[k]
        o[k - 1] = o[k] - length * unit(a[k - 1])
    return SimpleNamespace(name=name, o=o, a=a, q=q)


def contact_jacobian(o: np.ndarray, P: np.ndarray) -> np.ndarray:
    """J_F (eq. 22): d(contact point)/dq, 2 x s, for joint origins o (..., s, 2) and contact points P (..., 2)."""
    r = P[..., None, :] - o
    return np.stack([-r[..., 1], r[..., 0]], -2)


def sigma_min(J: np.ndarray) -> np.ndarray:
    """Least singular value of 2 x s matrices (...)."""
    A = J @ np.swapaxes(J, -1, -2)
    tr, det = A[..., 0, 0] + A[..., 1, 1], A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] ** 2
    return np.sqrt(np.maximum(0.5 * tr - np.sqrt(np.maximum(0.25 * tr**2 - det, 0.0)), 0.0))


# ---- scoring over the motion


@dataclass
class Motion:
    """The motion a hand is designed for: the objects' poses p_B at K samples
    (K x 3m, the first the run's start) and `path(finger, grasp, j, p_B, q0)`
    giving finger j's posture at every sample (K x s, NaN rows where it
    cannot follow: `workspace.finger_path`)."""

    p_B: np.ndarray
    path: object = None

    def postures(self, d: FingerDesign, grasp: Grasp, j: int) -> np.ndarray:
        if self.path is None:
            return d.q[None, :]
        return np.asarray(self.path(d.planar_finger(), grasp, j, self.p_B, d.q))


@dataclass
class Candidate:
    design: FingerDesign
    caps: np.ndarray  # K x (s + 1) x 2 x 2 capsule ends over the motion
    hw: np.ndarray  # their half widths
    terms: dict  # ratio of each requirement (1 = just met): what -> (ratio, detail)
    shape: FingerDesign | None = None  # the design as proposed, before its pad was sized to the travel

    @property
    def score(self) -> float:
        return min(v[0] for v in self.terms.values())


def evaluate(
    d: FingerDesign, grasp: Grasp, j: int, motion: Motion, gen: GeneratedHand, margin: float, resize=True, q=None
):
    """The candidate's own terms over the motion (objects, its own links,
    J_F, joint limits, the contact's travel along the pad); None when no
    posture follows the motion. With resize the pad is sized to the travel
    (the pad margin beyond it either side); without, the pad is kept and the
    contact's distance from its ends is a term. q: the postures when known (`quick_postures`)."""
    shape = d
    q = motion.postures(d, grasp, j) if q is None else q
    if np.isnan(q).any():
        return None
    f = d.planar_finger()
    K, s = q.shape
    o, T = np.empty((K, s, 2)), np.empty((K, 3))
    for k in range(K):
        o[k], T[k] = f.chain(q[k])
    fc = grasp.finger_contacts[j]
    ob = grasp.objects[fc.object]
    centres = motion.p_B.reshape(len(motion.p_B), -1, 3)[:, :, :2]
    e = np.stack([np.cos(T[:, 2]), np.sin(T[:, 2])], -1)
    nrm = np.stack([-e[:, 1], e[:, 0]], -1)
    P = centres[:, fc.object] - ob.radius * nrm  # the contact: where the pad line touches the disc
    along = np.sum((P - T[:, :2]) * e, -1) - d.contact  # the contact's travel from its place at the start
    travel = (max(-along.min(), 0.0), max(along.max(), 0.0))
    m = gen.pad_margin * d.scale
    # the pad's reach beyond the travel either side: as built when resized (the candidate's margins), else measured
    spare = (d.contact - travel[0], d.pad_length - d.contact - travel[1])
    if resize:
        spare = (d.contact, d.pad_length - d.contact)
        d = _with_pad(d, travel[0] + spare[0], travel[1] + spare[1])
        f = d.planar_finger()
        for k in range(K):
            o[k], T[k] = f.chain(q[k])
    pad_ratio = min(spare) / m * (1.0 + 1e-9)  # a candidate's least reach is one margin, up to round-off
    caps = capsule_ends(o, T, d.contact, d.stem, d.pad_length, d.pad_depth)
    hw, body = d.half_widths(), d.bodies()
    terms = {}
    gap, what = np.inf, ""
    for i, other in enumerate(grasp.objects):
        g = point_seg(centres[:, i, None, :], caps[..., 0, :], caps[..., 1, :]) - other.radius - hw  # K x caps
        if i == fc.object:
            g = g[:, :-1]
        if g.size and g.min() < gap:
            gap, what = float(g.min()), f"object {other.name}"
    for a_ in range(len(body)):
        for b_ in range(a_ + 1, len(body)):
            if body[b_] - body[a_] >= 2:
                g = seg_seg(caps[:, a_, 0], caps[:, a_, 1], caps[:, b_, 0], caps[:, b_, 1]) - hw[a_] - hw[b_]
                if g.min() < gap:
                    gap, what = float(g.min()), "its own links"
    terms["clearance"] = (gap / margin, gap_text(gap, what))
    reach = np.linalg.norm(np.diff(np.concatenate([o, P[:, None, :]], 1), axis=1), axis=-1).sum(-1)
    sig = sigma_min(contact_jacobian(o, P)) / reach
    terms["J_F"] = (float(sig.min()) / gen.min_sigma, f"J_F nearly singular (sigma_min/reach = {sig.min():.3g})")
    dq = np.abs(wrap(q - d.q)).max()
    terms["limits"] = ((LIMIT_SPAN - dq) / (0.5 * LIMIT_SPAN), f"a joint travels {np.degrees(dq):.0f} deg")
    terms["pad"] = (pad_ratio, f"the contact comes within {min(spare) * 1e3:.2f} mm of the pad's end")
    return Candidate(d, caps, hw, terms, shape)


def quick_postures(designs: list[FingerDesign], grasp: Grasp, j: int, p_B: np.ndarray, steps: int = 10) -> np.ndarray:
    """(C, K, s): finger j's posture at each of the K object poses p_B for
    each of the C candidate designs (of one joint count), for ranking them
    (`hand_search.design_hand`'s first stage): the equations of
    `workspace.finger_path` (pad tangent to the disc, rolling on it from the
    design's own contact, pad angle and the first sample's disc angle)
    solved by least-norm Newton steps from the nominal posture, all at once
    (no continuation, no self-motion: for two joints the same postures, for
    more the solution nearest the nominal to first order, as the run's
    self-motion term pulls it). NaN where they do not converge."""
    fc = grasp.finger_contacts[j]
    r = grasp.objects[fc.object].radius
    c = p_B[:, 3 * fc.object : 3 * fc.object + 2][None]  # 1 x K x 2
    phi = p_B[:, 3 * fc.object + 2][None] - p_B[0, 3 * fc.object + 2]
    fs = [d.planar_finger() for d in designs]
    base = np.stack([f.base for f in fs])[:, None, :]  # C x 1 x 3
    links = np.stack([f.links for f in fs])[:, None]  # C x 1 x s x 3
    s0 = np.array([d.contact for d in designs])[:, None]
    th0 = np.array([d.pad_angle for d in designs])[:, None]
    q = np.repeat(np.stack([d.q for d in designs])[:, None, :], len(p_B), axis=1)  # C x K x s
    s = q.shape[-1]

    def chain(q):
        T = np.broadcast_to(base, q.shape[:2] + (3,)).copy()
        o = np.empty(q.shape + (2,))
        for k in range(s):
            o[..., k, :] = T[..., :2]
            ang = T[..., 2] + q[..., k]
            lk = links[..., k, :]
            T = np.stack(
                [
                    T[..., 0] + np.cos(ang) * lk[..., 0] - np.sin(ang) * lk[..., 1],
                    T[..., 1] + np.sin(ang) * lk[..., 0] + np.cos(ang) * lk[..., 1],
                    ang + lk[..., 2],
                ],
                -1,
            )
        return o, T

    for _ in range(steps):
        o, T = chain(q)
        e = np.stack([np.cos(T[..., 2]), np.sin(T[..., 2])], -1)
        n = np.stack([-e[..., 1], e[..., 0]], -1)
        d = c - T[..., :2]
        res = np.stack([np.sum(n * d, -1) - r, np.sum(d * e, -1) - s0 + r * (phi - wrap(T[..., 2] - th0))], -1)
        dT = np.stack([-(T[..., None, 1] - o[..., 1]), T[..., None, 0] - o[..., 0]], -1)  # C x K x s x 2
        J = np.stack(
            [
                -np.sum(e * d, -1)[..., None] - np.sum(n[..., None, :] * dT, -1),
                np.sum(n * d, -1)[..., None] - np.sum(e[..., None, :] * dT, -1) - r,
            ],
            -2,
        )  # C x K x 2 x s
        A = J @ np.swapaxes(J, -1, -2)
        det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
        det = np.where(np.abs(det) > 1e-30, det, np.nan)
        y = (
            np.stack(
                [
                    A[..., 1, 1] * res[..., 0] - A[..., 0, 1] * res[..., 1],
                    A[..., 0, 0] * res[..., 1] - A[..., 1, 0] * res[..., 0],
                ],
                -1,
            )
            / det[..., None]
        )
        dq = -np.einsum("...ij,...i->...j", J, y)
        big = np.abs(dq).max(-1, keepdims=True)
        q = q + dq * np.minimum(1.0, 0.5 / np.maximum(big, 1e-300))
    o, T = chain(q)
    e = np.stack([np.cos(T[..., 2]), np.sin(T[..., 2])], -1)
    n = np.stack([-e[..., 1], e[..., 0]], -1)
    d = c - T[..., :2]
    res = np.maximum(np.abs(np.sum(n * d, -1) - r), np.abs(np.sum(d * e, -1) - s0 + r * (phi - wrap(T[..., 2] - th0))))
    return np.where((res < 1e-9)[..., None], q, np.nan)


def gap_text(gap: float, what: str) -> str:
    return f"overlapping {what} by {-gap * 1e3:.2f} mm" if gap < 0 else f"within {gap * 1e3:.2f} mm of {what}"


def _with_pad(d: FingerDesign, below: float, above: float) -> FingerDesign:
    """The design with its pad reaching `below` and `above` from the contact."""
    e = unit(d.pad_angle)
    P = d.pad_origin + d.contact * e
    return FingerDesign(
        d.name, d.o, d.a, d.q, d.lengths, d.stem, below + above, below, P - below * e, d.pad_angle, d.scale
    )


def pair_gap(cands: list[Candidate], other: Candidate) -> np.ndarray:
    """Least gap over the motion between each of `cands` and `other`."""
    A = np.stack([c.caps for c in cands])[:, :, :, None]  # C x K x caps x 1 x 2 x 2
    B = other.caps[None, :, None]  # 1 x K x 1 x caps x 2 x 2
    g = seg_seg(A[..., 0, :], A[..., 1, :], B[..., 0, :], B[..., 1, :])
    hw = np.stack([c.hw for c in cands])[:, None, :, None] + other.hw[None, None, None, :]
    return (g - hw).reshape(len(cands), -1).min(axis=1)


def candidates(grasp: Grasp, j: int, gen: GeneratedHand) -> list[FingerDesign]:
    """Every candidate shape of finger j, in order of preference."""
    fc = grasp.finger_contacts[j]
    ob = grasp.objects[fc.object]
    P, n, r = ob.position + ob.radius * fc.direction, -fc.direction, ob.radius
    s = gen.joints
    devs = np.radians(gen.approach_deg)
    free = min(s - 1, 2)  # links whose direction is chosen; earlier ones continue the first of these
    m = gen.pad_margin * r
    out = []
    for ratio, stem, (lo, hi) in itertools.product(gen.link_lengths, gen.stem_lengths, PAD_REACH):
        for combo in itertools.product(devs, repeat=free):
            dev = [combo[0]] * (s - 1 - free) + list(combo)
            out.append(finger_design(fc.finger, P, n, [ratio * r] * (s - 1), dev, stem * r, lo * m, hi * m, r))
    return out
