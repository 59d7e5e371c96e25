"""Section X: the lifting push on a grasp of the Fig. 3(a) kind, from the
motion constraint alone (eq. 6, p_B-dot = B L^-1 p_LF-dot).

A grasp is of the Fig. 3(a) kind (`fig3a_kind`) when it is planar, has two
objects touching once (r = 1) and two finger contacts, one on each object,
and satisfies Condition 1 (L is square and invertible, so every finger
motion gives one object motion). The *horizontal inward push* moves each
finger contact point horizontally towards the other object at speed v; eq. 6
gives the objects' velocities. The paper's rule (stated without proof, as a
*sufficient* condition): both objects rise when every finger contact is
lower than the horizontal line through the objects' contact point.

When the rule is exact and when only sufficient (derived by hand from the
rolling constraints, eqs. 1-2; docs/explanation/lift.md). Let Q be the
objects' contact, P_i the finger contacts (on the outer sides: the left
one left of Q, the right one right of it), h_i = Q_y - P_iy the height of Q
above P_i and e_i = |Q_x - P_ix|. For inward pushes of any speeds v1, v2 > 0,
rolling gives phi-dot_1 (Q - P1) - phi-dot_2 (Q - P2) = (0, v1 + v2) and
y-dot_i = -phi-dot_i R_i d_ix (d_i the unit vector from centre i to P_i):
the two objects always move vertically the same way, and they rise exactly
when

    h1 / e1 + h2 / e2 > 0                          (`lift_slope_sum`)

(the tangents of the angles at which each finger contact sees Q, summed).
So the rule (h1 > 0 and h2 > 0) is **sufficient** for any radii; it is
**exact** when the two contacts are at the same height (h1 = h2: the sum has
the sign of h), which is the case for the mirror-symmetric grasp of equal
discs the lift run uses; with contacts at different heights a finger above
the line can still be outweighed (tests/test_lift.py: unequal discs, one
contact above the line, eq. 6 lifts).

For the symmetric grasp (equal radii R, centres level, contacts at angle
alpha on the left disc and 180 deg - alpha on the right), eq. 6 gives by
hand y-dot = v cot(alpha), phi-dot_1 = -phi-dot_2 = -v / (R sin alpha),
x-dot = 0: upward exactly when sin(alpha) < 0 (contacts below the line), the
objects turning in opposite directions like gears (docs/decisions/lift-rule-reading.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rolldrake.analysis.constraints import constraint_matrices
from rolldrake.analysis.grasp import Grasp, GraspError, grasp_from_dict
from rolldrake.analysis.motion import Motion, motion
from rolldrake.analysis.rank import numerical_rank


@dataclass(frozen=True)
class PushResponse:
    """Eq. 6 for the horizontal inward push of speed v (m/s)."""

    speed: float
    pdot_LF: np.ndarray  # 2 n: finger contact point velocities (x, y per finger)
    zeta_dot: np.ndarray  # I_M
    pdot_B: np.ndarray  # m x 3: x-dot, y-dot, phi-dot per object
    finger_heights: np.ndarray  # n: y of each finger contact minus y of the objects' contact
    rule_lifts: bool  # the paper's rule: every finger contact below the objects' contact line
    eq6_lifts: bool  # eq. 6: every object's y-dot > 0

    def to_dict(self, grasp: Grasp) -> dict:
        return {
            "push_speed": self.speed,
            "finger_contact_height": dict(
                zip((fc.finger for fc in grasp.finger_contacts), map(float, self.finger_heights))
            ),
            "object_velocity": {
                o.name: dict(zip(("x", "y", "phi"), map(float, v))) for o, v in zip(grasp.objects, self.pdot_B)
            },
            "rule_lifts": self.rule_lifts,
            "eq6_lifts": self.eq6_lifts,
        }


def motion_of(grasp: Grasp) -> Motion:
    """zeta, B and L (eqs. 5-6) of the grasp, without the force analysis
    (Conditions 2-3 are not needed for the push)."""
    cm = constraint_matrices(grasp)
    I_M = cm.DL_DB.shape[1] - numerical_rank(cm.DL_DB).rank
    return motion(grasp, cm, I_M)


def fig3a_kind(grasp: Grasp, mot: Motion | None = None) -> str | None:
    """None when the grasp is of the Fig. 3(a) kind, else why not (one phrase)."""
    if grasp.dimension != 2:
        return "not planar"
    if grasp.m != 2 or grasp.r != 1 or grasp.n != 2:
        return f"needs 2 objects touching once and 2 fingers (has m = {grasp.m}, r = {grasp.r}, n = {grasp.n})"
    if sorted(fc.object for fc in grasp.finger_contacts) != [0, 1]:
        return "needs one finger contact on each object"
    mot = mot or motion_of(grasp)
    if not mot.condition_1:
        return "Condition 1 fails (the fingers do not determine the objects' motion)"
    return None


def object_contact_point(grasp: Grasp) -> np.ndarray:
    """World position of the (single) contact between the two objects."""
    oc = grasp.object_contacts[0]
    a, b = grasp.objects[oc.i], grasp.objects[oc.l]
    d = b.position - a.position
    return a.position + a.radius * d / np.linalg.norm(d)


def finger_contact_points(grasp: Grasp) -> np.ndarray:
    """n x 2 world positions of the finger contacts."""
    return np.array(
        [
            grasp.objects[fc.object].position + grasp.objects[fc.object].radius * fc.direction
            for fc in grasp.finger_contacts
        ]
    )


def inward_directions(grasp: Grasp) -> np.ndarray:
    """n x 2: the horizontal unit vector from each finger's object towards the other object."""
    out = []
    for fc in grasp.finger_contacts:
        own, other = grasp.objects[fc.object], grasp.objects[1 - fc.object]
        out.append([np.sign(other.position[0] - own.position[0]) or 1.0, 0.0])
    return np.array(out)


def lift_slope_sum(grasp: Grasp) -> float:
    """h1 / e1 + h2 / e2 (module docstring): positive exactly when eq. 6's
    horizontal inward push lifts both objects of a grasp of the Fig. 3(a)
    kind whose finger contacts lie on the outer sides."""
    Q = object_contact_point(grasp)
    P = finger_contact_points(grasp)
    return float(sum((Q[1] - p[1]) / abs(Q[0] - p[0]) for p in P))


def eq6_object_velocities(grasp: Grasp, pdot_LF: np.ndarray, mot: Motion | None = None) -> np.ndarray:
    """p_B-dot = B zeta-dot with L zeta-dot = p_LF-dot (eq. 6; least squares
    when L is not square). Returns m x 3."""
    mot = mot or motion_of(grasp)
    zeta_dot = np.linalg.lstsq(mot.L, np.asarray(pdot_LF, float).ravel(), rcond=None)[0]
    return (mot.B @ zeta_dot).reshape(grasp.m, 3)


def horizontal_push(grasp: Grasp, speed: float = 1.0, mot: Motion | None = None) -> PushResponse:
    """The objects' velocities under the horizontal inward push (eq. 6) and
    the paper's rule, for a grasp of the Fig. 3(a) kind (GraspError otherwise)."""
    mot = mot or motion_of(grasp)
    why = fig3a_kind(grasp, mot)
    if why:
        raise GraspError(f"{grasp.source}: not a grasp of the Fig. 3(a) kind: {why}")
    pdot_LF = (speed * inward_directions(grasp)).ravel()
    zeta_dot = np.linalg.solve(mot.L, pdot_LF)
    pdot_B = (mot.B @ zeta_dot).reshape(grasp.m, 3)
    heights = finger_contact_points(grasp)[:, 1] - object_contact_point(grasp)[1]
    return PushResponse(
        speed, pdot_LF, zeta_dot, pdot_B, heights, bool(np.all(heights < 0)), bool(np.all(pdot_B[:, 1] > 0))
    )


def section_x(grasp: Grasp, mot: Motion | None = None) -> dict | None:
    """The report's `section_x`: for a grasp of the Fig. 3(a) kind, eq. 6
    under the horizontal inward push of 1 m/s and the paper's rule; None otherwise."""
    mot = mot or motion_of(grasp)
    if fig3a_kind(grasp, mot) is not None:
        return None
    return horizontal_push(grasp, 1.0, mot).to_dict(grasp)


def symmetric_fig3a(
    alpha_deg: float, radius: float = 0.1, mass: float = 1.0, friction: float = 0.5, source: str = "<fig3a>"
) -> Grasp:
    """Fig. 3(a) with equal discs side by side (centres level, touching at the
    origin), the left finger at angle alpha on the left disc and the right
    finger mirrored (180 deg - alpha on the right disc)."""
    return grasp_from_dict(
        {
            "dimension": 2,
            "friction": friction,
            "objects": [
                {"name": "left", "radius": radius, "mass": mass, "position": [-radius, 0.0]},
                {"name": "right", "radius": radius, "mass": mass, "position": [radius, 0.0]},
            ],
            "finger_contacts": [
                {"finger": "f1", "object": "left", "angle_deg": float(alpha_deg)},
                {"finger": "f2", "object": "right", "angle_deg": 180.0 - float(alpha_deg)},
            ],
            "object_contacts": [["left", "right"]],
        },
        source=source,
    )
