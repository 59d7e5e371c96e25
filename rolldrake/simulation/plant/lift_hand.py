"""The Section X hand and table, built with the plant's API from numbers
(`LiftFinger`, `Table`): two mirrored planar fingers of three (or more)
links hanging from above, whose distal links touch the two cylinders from
the sides below the line of centres, and a table under the cylinders.

The left finger wraps counter-clockwise round the left disc (its links'
inner surfaces are the links' x axes, facing +y); the right finger is its
mirror image about the objects' contact point (inner surfaces facing -y,
torques of opposite sign). At the design posture the distal link is tangent
to the disc at the grasp's contact angle alpha, the contact `contact_offset`
from the distal joint, and each earlier link turns by `bends_deg` away from
the disc; the base is fixed there. Another contact angle (the sweep) is
reached from the same base by the two-link inverse kinematics of the first
two links (docs/decisions/lift-parameters.md)."""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, SpatialInertia

from rolldrake.analysis.grasp import Grasp
from rolldrake.inputs.errors import InputError
from rolldrake.simulation.plant.geometry import pose, seg_point, unit
from rolldrake.simulation.plant.objects import ContactParameters, proximity

LINK_COLOR = [0.55, 0.55, 0.6, 1.0]
DISTAL_COLOR = [0.85, 0.45, 0.1, 1.0]
TABLE_COLOR = [0.55, 0.4, 0.25, 1.0]


class LiftGeometryError(InputError):
    """A finger cannot be placed (out of reach, links in the table or the discs)."""


@dataclass
class LiftFinger:
    """Scenario field `finger`: both fingers (the right one mirrors the left).

    link_lengths: proximal .. distal [m]; bends_deg: the angle between each
    link and the next at the design posture (len = links - 1, positive:
    towards the disc); contact_offset: the contact's distance from the distal
    joint along the distal link [m]; torques: the constant joint torques of
    the left finger [N m], counter-clockwise (closing) positive, the right
    finger's are their negatives; damping: viscous joint damping [N m s/rad]
    (the joints' own friction, not a controller); q_span_deg: each joint may
    turn this far either way from the design posture."""

    link_lengths: list[float] = field(default_factory=lambda: [0.06, 0.08, 0.05])
    bends_deg: list[float] = field(default_factory=lambda: [45.0, 45.0])
    contact_offset: float = 0.04
    link_width: float = 0.006
    link_mass: float = 0.02
    torques: list[float] = field(default_factory=lambda: [0.4, 0.4, 0.2])
    damping: float = 0.002
    q_span_deg: float = 120.0


@dataclass
class Table:
    """Scenario field `table`: its top is at the lowest point of the discs."""

    friction: float = 0.5
    thickness: float = 0.02
    half_width: float = 0.25


@dataclass(frozen=True)
class FingerPose:
    """One finger at one posture: world joint origins o (s x 2) and link
    angles a (s); side +1 (left, inner side +y) or -1 (right, inner side -y)."""

    o: np.ndarray
    a: np.ndarray
    side: int

    def q(self, a_base: float) -> np.ndarray:
        """Joint angles for a base frame turned by a_base (each in (-pi, pi])."""
        return (np.diff(np.r_[a_base, self.a]) + np.pi) % (2 * np.pi) - np.pi

    def tip(self, lengths) -> np.ndarray:
        return self.o[-1] + lengths[-1] * unit(self.a[-1])


def left_design(c: np.ndarray, R: float, alpha: float, spec: LiftFinger) -> FingerPose:
    """The left finger's design posture for contact angle alpha [rad] on the disc (c, R)."""
    L = spec.link_lengths
    a = np.empty(len(L))
    a[-1] = alpha + np.pi / 2  # counter-clockwise tangent at the contact
    for k in range(len(L) - 1, 0, -1):
        a[k - 1] = a[k] - np.radians(spec.bends_deg[k - 1])
    o = np.empty((len(L), 2))
    o[-1] = c + R * unit(alpha) - spec.contact_offset * unit(a[-1])
    for k in range(len(L) - 1, 0, -1):
        o[k - 1] = o[k] - L[k - 1] * unit(a[k - 1])
    return FingerPose(o, a, +1)


def left_reach(
    base: np.ndarray, design: FingerPose, c: np.ndarray, R: float, alpha: float, spec: LiftFinger
) -> FingerPose:
    """The left finger from `base` touching the disc at alpha (the contact
    `contact_offset` along the distal link): the links before the last two
    keep their design angles; the two before the distal joint solve a two-link
    inverse kinematics on the design's elbow side."""
    L = spec.link_lengths
    s = len(L)
    a = design.a.copy()
    a[-1] = alpha + np.pi / 2
    o = design.o.copy()
    o[-1] = c + R * unit(alpha) - spec.contact_offset * unit(a[-1])
    o[0] = base
    for k in range(1, s - 2):  # fixed leading links (fingers of more than three links)
        o[k] = o[k - 1] + L[k - 1] * unit(a[k - 1])
    A, T = o[s - 3] if s >= 3 else base, o[-1]
    l1, l2 = L[s - 3], L[s - 2]
    d = T - A
    dist = np.linalg.norm(d)
    if not (abs(l1 - l2) < dist < l1 + l2):
        raise LiftGeometryError(
            f"finger: cannot reach the contact at {np.degrees(alpha):.1f} deg from its base ({dist:.4f} m away, links "
            f"{l1} + {l2} m)"
        )
    dd, de = design.o[-1] - design.o[s - 3], design.o[s - 2] - design.o[s - 3]
    elbow = np.sign(dd[0] * de[1] - dd[1] * de[0]) or 1.0
    cosb = (l1**2 + dist**2 - l2**2) / (2 * l1 * dist)
    ang = np.arctan2(d[1], d[0]) + elbow * np.arccos(np.clip(cosb, -1, 1))
    o[s - 2] = A + l1 * unit(ang)
    a[s - 3] = ang
    a[s - 2] = np.arctan2(*(T - o[s - 2])[::-1])
    # keep each joint's turn in (-pi, pi]
    a = np.r_[a[0], a[0] + np.cumsum((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)]
    return FingerPose(o, a, +1)


def mirror(p: FingerPose, x0: float) -> FingerPose:
    """The mirror image about the vertical line x = x0."""
    o = p.o.copy()
    o[:, 0] = 2 * x0 - o[:, 0]
    return FingerPose(o, np.pi - p.a, -p.side)


def check_clear(p: FingerPose, spec: LiftFinger, grasp: Grasp, own: int, table_top: float, name: str) -> None:
    """At the start only the distal link touches (its own disc); every link's
    outer edge is above the table (LiftGeometryError otherwise)."""
    L, w = spec.link_lengths, spec.link_width
    for k in range(len(L)):
        a0 = p.o[k]
        a1 = a0 + L[k] * unit(p.a[k])
        out = -p.side * w * unit(p.a[k] + np.pi / 2)  # the outer side of the link
        for q in (a0, a1, a0 + out, a1 + out):
            if q[1] < table_top + 1e-4:
                raise LiftGeometryError(
                    f"finger {name}: link {k + 1} reaches into the table ({q[1] - table_top:+.4f} m)"
                )
        for i, ob in enumerate(grasp.objects):
            if k == len(L) - 1 and i == own:
                continue
            gap = seg_point(ob.position, a0, a1) - ob.radius
            if gap < 0.05 * ob.radius:
                raise LiftGeometryError(
                    f"finger {name}: link {k + 1} starts {gap * 1e3:.1f} mm from disc {ob.name!r} (only the distal "
                    "link may touch)"
                )


def add_table(plant, top: float, table: Table, contact: ContactParameters, depth: float):
    """A box welded to the world, its top face at y = top (rigid)."""
    X = RigidTransform([0.0, top - table.thickness / 2, 0.0])
    box = Box(2 * table.half_width, table.thickness, depth)
    plant.RegisterCollisionGeometry(plant.world_body(), X, box, "table", proximity(contact, table.friction))
    plant.RegisterVisualGeometry(plant.world_body(), X, box, "table_visual", TABLE_COLOR)


def add_lift_finger(
    plant, name: str, design: FingerPose, spec: LiftFinger, mu: float, contact: ContactParameters, depth: float
):
    """Model instance `lift::<name>`: revolute joints j1..js about z (each
    actuated, with the spec's damping and limits round the design posture),
    links with one collision box each, their inner surface on the link's x
    axis. Returns the model instance; the joints' design angles are their defaults."""
    inst = plant.AddModelInstance(f"lift::{name}")
    L, w = spec.link_lengths, spec.link_width
    parent = plant.AddFrame(FixedOffsetFrame(f"{name}_base", plant.world_frame(), pose(design.o[0], design.a[0]), inst))
    plant.RegisterVisualGeometry(
        plant.world_body(),
        pose(design.o[0], 0.0),
        Cylinder(1.5 * w, depth),
        f"{name}_base_visual",
        [0.3, 0.3, 0.3, 1.0],
    )
    q0 = design.q(design.a[0])
    span = np.radians(spec.q_span_deg)
    for k, Lk in enumerate(L):
        centre = RigidTransform([Lk / 2, -design.side * w / 2, 0.0])
        inertia = SpatialInertia.SolidBoxWithMass(spec.link_mass, Lk, w, depth).Shift(-centre.translation())
        body = plant.AddRigidBody(f"link{k + 1}", inst, inertia)
        joint = plant.AddJoint(RevoluteJoint(f"j{k + 1}", parent, body.body_frame(), [0.0, 0.0, 1.0], spec.damping))
        joint.set_position_limits([q0[k] - span], [q0[k] + span])
        joint.set_default_angle(q0[k])
        plant.AddJointActuator(f"j{k + 1}", joint)
        box = Box(Lk, w, depth)
        color = DISTAL_COLOR if k == len(L) - 1 else LINK_COLOR
        plant.RegisterCollisionGeometry(body, centre, box, f"link{k + 1}", proximity(contact, mu))
        plant.RegisterVisualGeometry(body, centre, box, f"link{k + 1}_visual", color)
        if k + 1 < len(L):
            parent = plant.AddFrame(
                FixedOffsetFrame(f"link{k + 1}_tip", body.body_frame(), RigidTransform([Lk, 0.0, 0.0]), inst)
            )
    return inst


def push_torques(p: FingerPose, c: np.ndarray, R: float, alpha: float, force: float) -> np.ndarray:
    """The left finger's joint torques J^T f that press its distal link on the
    disc (c, R) at angle alpha along the contact normal with `force` [N], at
    posture p: tau_k = force * ((P - o_k) x n), n the inward normal."""
    P = c + R * unit(alpha)
    n = -unit(alpha)
    r = P - p.o
    return force * (r[:, 0] * n[1] - r[:, 1] * n[0])
