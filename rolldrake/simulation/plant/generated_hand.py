"""A hand made for a grasp: one planar finger per finger contact, placed so
that at its nominal posture the middle of its pad touches the object at the
contact angle, built with the plant's API from the grasp's numbers.

Each finger has `joints` links of length `link_ratio` times its object's
radius, the distal link (the pad) `pad_ratio` times. Going back from the
pad, each further joint bends by the same angle, the links running behind
the pad (away from the object). Candidates (total bends `bends`, by default
60 deg first, between the elbow that best conditions J_F (90 deg) and the one
that best lets the pad move along its normal (0 deg); the chain leaving the
pad at either end) are tried in that order and the first combination in
which no link comes within `clearance` of another finger or of an object
(other than the pad on its own object) is kept (docs/decisions/generated-hand-links.md).
"""

import itertools
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, SpatialInertia

from rolldrake.analysis.grasp import Grasp
from rolldrake.simulation.plant.geometry import pose, seg_point, seg_seg, unit
from rolldrake.simulation.plant.hand import HandError
from rolldrake.simulation.plant.objects import (
    ContactParameters,
    combined_friction,
    object_friction,
    pad_friction_for,
    proximity,
)

#: Link and pad widths as fractions of the link length; the pad collides as a
#: box PAD_DEPTH thick behind its surface (a disc presses in by millimetres
#: under SAP; a thin box could be passed through).
LINK_WIDTH, PAD_WIDTH, PAD_DEPTH = 0.12, 0.1, 0.3
#: Joint limits: nominal +- this [rad].
LIMIT_SPAN = np.pi / 2
LINK_COLOR = [0.55, 0.55, 0.6, 1.0]
PAD_COLOR = [0.85, 0.45, 0.1, 1.0]


@dataclass
class GeneratedHand:
    """Scenario field `generated_hand`: the hand made when no hand file is given."""

    joints: int = 2
    link_mass: float = 0.01  # kg per link (Section VIII-B)
    link_ratio: float = 1.0  # link length / radius of the finger's object
    pad_ratio: float = 1.5  # pad (distal link) length / radius of the finger's object
    # total bends tried, in order of preference [deg]; each joint after the first turns by bend / (joints - 1)
    bends: list[float] = field(default_factory=lambda: [60.0, 45.0, 75.0, 90.0])
    clearance: float = 0.05  # least gap, as a fraction of the smallest radius


@dataclass(frozen=True)
class FingerDesign:
    """One generated finger: joint origins o (s x 2) at the nominal posture,
    the angle of each joint's moving frame a (s), nominal joint angles q, link
    length, whether the chain leaves the pad at its far end (mirror)."""

    name: str
    o: np.ndarray
    a: np.ndarray
    q: np.ndarray
    length: float
    pad_length: float
    mirror: bool
    pad_origin: np.ndarray  # distal frame origin (pad from x = 0 to length)
    pad_angle: float

    def capsules(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """(end, end, half width) of each link; the last is the pad's body."""
        caps = [(self.o[k], self.o[k + 1], 0.5 * LINK_WIDTH * self.length) for k in range(len(self.o) - 1)]
        e = unit(self.pad_angle)
        inward = -0.5 * PAD_WIDTH * self.length * np.array([-e[1], e[0]])
        caps.append(
            (self.pad_origin + inward, self.pad_origin + self.pad_length * e + inward, 0.5 * PAD_WIDTH * self.length)
        )
        return caps


def finger_design(name, P, n, length, pad_length, joints, bend, mirror) -> FingerDesign:
    """The finger whose pad middle touches P with outward normal n (at the object)."""
    e = np.array([n[1], -n[0]])  # pad direction: its +y (e^perp) is n
    psi = np.arctan2(e[1], e[0])
    pad_origin = P - 0.5 * pad_length * e
    o = np.empty((joints, 2))
    a = np.empty(joints)
    q = np.zeros(joints)
    beta = np.radians(bend) / (joints - 1)
    o[-1] = pad_origin + (pad_length * e if mirror else 0.0)
    a[-1] = psi + (np.pi if mirror else 0.0)
    for k in range(joints - 1, 0, -1):
        q[k] = beta if mirror else -beta
        a[k - 1] = a[k] - q[k]
        o[k - 1] = o[k] - length * unit(a[k - 1])
    return FingerDesign(name, o, a, q, length, pad_length, mirror, pad_origin, psi)


def clearance(design: FingerDesign, own_object: int, grasp: Grasp, others: list[FingerDesign]) -> float:
    """Least gap between this finger's links and the objects (the pad may touch
    its own object) and the links of the other fingers."""
    gap = np.inf
    caps = design.capsules()
    for k, (a, b, hw) in enumerate(caps):
        for i, ob in enumerate(grasp.objects):
            if k == len(caps) - 1 and i == own_object:
                continue
            gap = min(gap, seg_point(ob.position, a, b) - ob.radius - hw)
        for other in others:
            for c, d, hw2 in other.capsules():
                gap = min(gap, seg_seg(a, b, c, d) - hw - hw2)
    return gap


def design_hand(grasp: Grasp, gen: GeneratedHand, budget: int = 20000) -> list[FingerDesign]:
    """Choose every finger (bend, end of the pad) by depth-first search in the
    order of preference, so that no link comes within the clearance of another
    finger or an object. Raises HandError naming a finger that cannot be placed."""
    if gen.joints < 2:
        raise HandError(
            f"generated_hand.joints: a planar finger needs at least two joints (Section IX), got {gen.joints}"
        )
    margin = gen.clearance * min(o.radius for o in grasp.objects)
    options = []
    for fc in grasp.finger_contacts:
        ob = grasp.objects[fc.object]
        P, n = ob.position + ob.radius * fc.direction, -fc.direction
        length, pad = gen.link_ratio * ob.radius, gen.pad_ratio * ob.radius
        options.append(
            [
                finger_design(fc.finger, P, n, length, pad, gen.joints, bend, mirror)
                for bend, mirror in itertools.product(gen.bends, (False, True))
            ]
        )
    chosen: list[FingerDesign] = []
    deepest = [0]
    visits = [0]

    def search(j: int) -> bool:
        if j == len(options):
            return True
        for d in options[j]:
            visits[0] += 1
            if visits[0] > budget:
                return False
            if clearance(d, grasp.finger_contacts[j].object, grasp, chosen) >= margin:
                chosen.append(d)
                deepest[0] = max(deepest[0], j + 1)
                if search(j + 1):
                    return True
                chosen.pop()
        return False

    if not search(0):
        j = min(deepest[0], len(options) - 1)
        raise HandError(
            f"finger {grasp.finger_contacts[j].finger}: no collision-free placement of a {gen.joints}-joint finger "
            f"(links {gen.link_ratio:g} x radius, clearance {margin:.3g} m); give a hand file"
        )
    return chosen


def add_generated_hand(plant, grasp: Grasp, gen: GeneratedHand, contact: ContactParameters) -> list[FingerDesign]:
    """Add the designed fingers to the plant: model instance `hand::<finger>`,
    revolute joints j1..js about z with actuators, links with box visuals, the
    pad (the distal link's only collision geometry) with the friction that
    combines with the objects' to the grasp's coefficient."""
    designs = design_hand(grasp, gen)
    mu_o = object_friction(grasp)
    for d, fc in zip(designs, grasp.finger_contacts):
        inst = plant.AddModelInstance(f"hand::{d.name}")
        s, L = len(d.q), d.length
        mu_pad = pad_friction_for(fc.friction, mu_o)
        if not (mu_pad > 0 and np.isclose(combined_friction(mu_pad, mu_o), fc.friction)):
            raise HandError(
                f"finger {d.name}: friction {fc.friction} cannot be reached with objects of friction {mu_o} (needs < "
                f"{2 * mu_o:g})"
            )
        parent = plant.AddFrame(
            FixedOffsetFrame(f"{d.name}_base", plant.world_frame(), pose(d.o[0], d.a[0] - d.q[0]), inst)
        )
        plant.RegisterVisualGeometry(
            plant.world_body(),
            pose(d.o[0], 0.0),
            Cylinder(0.12 * L, 0.3 * L),
            f"{d.name}_base_visual",
            [0.3, 0.3, 0.3, 1.0],
        )
        depth = 0.2 * L
        for k in range(s):
            distal = k == s - 1
            Lk = d.pad_length if distal else L  # this link's length
            w = PAD_WIDTH * L if distal else LINK_WIDTH * L
            centre = RigidTransform([Lk / 2, -w / 2 if distal else 0.0, 0.0])
            inertia = SpatialInertia.SolidBoxWithMass(gen.link_mass, Lk, w, depth).Shift(-centre.translation())
            body = plant.AddRigidBody(f"link{k + 1}", inst, inertia)
            # link frames sit at their joint, x along the link; the distal one is the pad frame
            X_body_joint = pose([Lk, 0.0], np.pi) if (distal and d.mirror) else RigidTransform()
            child = plant.AddFrame(FixedOffsetFrame(f"link{k + 1}_joint", body.body_frame(), X_body_joint, inst))
            joint = plant.AddJoint(RevoluteJoint(f"j{k + 1}", parent, child, [0.0, 0.0, 1.0]))
            joint.set_position_limits([d.q[k] - LIMIT_SPAN], [d.q[k] + LIMIT_SPAN])
            joint.set_default_angle(d.q[k])
            plant.AddJointActuator(f"j{k + 1}", joint)
            if distal:
                plant.RegisterVisualGeometry(body, centre, Box(Lk, w, 1.5 * depth), "pad_visual", PAD_COLOR)
                behind = RigidTransform([Lk / 2, -PAD_DEPTH * L / 2, 0.0])
                plant.RegisterCollisionGeometry(
                    body, behind, Box(Lk, PAD_DEPTH * L, 1.5 * depth), "pad", proximity(contact, mu_pad)
                )
            else:
                plant.RegisterVisualGeometry(body, centre, Box(L, w, depth), f"link{k + 1}_visual", LINK_COLOR)
                parent = plant.AddFrame(
                    FixedOffsetFrame(f"link{k + 1}_tip", body.body_frame(), RigidTransform([L, 0.0, 0.0]), inst)
                )
    return designs
