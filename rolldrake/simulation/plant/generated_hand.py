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
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, RotationalInertia, SpatialInertia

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
from rolldrake.simulation.plant.sdf_pose import GzPose, planar_pose, resolve, root_pose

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


@dataclass(frozen=True)
class LinkLayout:
    """One link of a generated finger as both builds use it (`finger_layout`):
    its `<pose>` (x, y, yaw) relative to the previous link (the model frame
    for link 1), its joint's pose (x, y, yaw) in the link (None: the link
    frame), joint limits, the inertia's centre (x, y) and moments about it,
    the visual (name, centre, box size, colour) and the pad's collision box
    (centre, size; None but on the distal link)."""

    name: str
    pose: tuple[float, float, float]
    joint_pose: tuple[float, float, float] | None
    limits: tuple[float, float]
    mass: float
    centre: tuple[float, float]
    moments: tuple[float, float, float]
    visual: tuple[str, tuple[float, float], tuple[float, float, float], list[float]]
    collision: tuple[tuple[float, float], tuple[float, float, float]] | None


def finger_layout(d: FingerDesign, link_mass: float) -> list[LinkLayout]:
    """The numbers of finger d's links that `add_generated_hand` builds the
    plant from and `hand_file.hand_sdf` writes (docs/decisions/hand-file-round-trip.md):
    link frames at their joint with x along the link; the mirrored pad's
    joint at the pad's far end turned by pi."""
    s, L = len(d.q), d.length
    depth = 0.2 * L
    links = []
    for k in range(s):
        distal = k == s - 1
        Lk = d.pad_length if distal else L  # this link's length
        w = PAD_WIDTH * L if distal else LINK_WIDTH * L
        if k == 0:  # joint 1 at the base, at zero joint angle
            pose = (float(d.o[0][0]), float(d.o[0][1]), float(d.a[0] - d.q[0]))
        elif distal and d.mirror:
            pose = (L + Lk, 0.0, -np.pi)
        else:
            pose = (L, 0.0, 0.0)
        I_ = SpatialInertia.SolidBoxWithMass(link_mass, Lk, w, depth).CalcRotationalInertia().get_moments()
        links.append(
            LinkLayout(
                name=f"link{k + 1}",
                pose=pose,
                joint_pose=(Lk, 0.0, np.pi) if distal and d.mirror else None,
                limits=(float(d.q[k] - LIMIT_SPAN), float(d.q[k] + LIMIT_SPAN)),
                mass=link_mass,
                centre=(Lk / 2, -w / 2 if distal else 0.0),
                moments=tuple(float(m) for m in I_),
                visual=("pad_visual", (Lk / 2, -w / 2), (Lk, w, 1.5 * depth), PAD_COLOR)
                if distal
                else (f"link{k + 1}_visual", (Lk / 2, 0.0), (L, w, depth), LINK_COLOR),
                collision=((Lk / 2, -PAD_DEPTH * L / 2), (Lk, PAD_DEPTH * L, 1.5 * depth)) if distal else None,
            )
        )
    return links


def layout_frames(links: list[LinkLayout]):
    """Per link, (X_PJ, X_CJ, X_LV, X_LG, M_BBo_B) as Drake's SDFormat parser
    computes them from the file `hand_file.hand_sdf` writes (`sdf_pose`): the
    joint frame on the parent (on the world for joint 1; None: the parent's
    body frame), on the child, the visual's and the collision's poses in the
    link (X_LG None without collision) and the spatial inertia."""
    out = []
    edges: list = []  # pose-graph edges from the model frame to the previous link, last first
    for k, lk in enumerate(links):
        link = [planar_pose(*lk.pose), *edges]
        joint = [planar_pose(*lk.joint_pose) if lk.joint_pose else GzPose(), *link]
        X_CJ = resolve(joint, link)
        X_PJ = RigidTransform().multiply(resolve(joint, [])) if k == 0 else resolve(joint, edges)
        if X_PJ.IsExactlyIdentity():
            X_PJ = None
        in_link = root_pose(link).inverse() * root_pose(link)  # sdf::SemanticPose::Resolve of a visual

        X_BBi = planar_pose(*lk.centre).rigid_transform()  # <inertial><pose>
        I_Bi = RotationalInertia(*lk.moments, 0.0, 0.0, 0.0)
        M = SpatialInertia.MakeFromCentralInertia(lk.mass, X_BBi.translation(), I_Bi.ReExpress(X_BBi.rotation()))
        X_LG = (in_link * planar_pose(*lk.collision[0])).rigid_transform() if lk.collision else None
        out.append((X_PJ, X_CJ, (in_link * planar_pose(*lk.visual[1])).rigid_transform(), X_LG, M))
        edges = link
    return out


def add_generated_hand(plant, grasp: Grasp, gen: GeneratedHand, contact: ContactParameters) -> list[FingerDesign]:
    """Add the designed fingers to the plant: model instance `hand::<finger>`,
    revolute joints j1..js about z with actuators, links with box visuals, the
    pad (the distal link's only collision geometry) with the friction that
    combines with the objects' to the grasp's coefficient. Frames and
    inertias are those the hand's SDF file parses to (`layout_frames`)."""
    designs = design_hand(grasp, gen)
    mu_o = object_friction(grasp)
    for d, fc in zip(designs, grasp.finger_contacts):
        inst = plant.AddModelInstance(f"hand::{d.name}")
        L = d.length
        mu_pad = pad_friction_for(fc.friction, mu_o)
        if not (mu_pad > 0 and np.isclose(combined_friction(mu_pad, mu_o), fc.friction)):
            raise HandError(
                f"finger {d.name}: friction {fc.friction} cannot be reached with objects of friction {mu_o} (needs < "
                f"{2 * mu_o:g})"
            )
        plant.RegisterVisualGeometry(
            plant.world_body(),
            pose(d.o[0], 0.0),
            Cylinder(0.12 * L, 0.3 * L),
            f"{d.name}_base_visual",
            [0.3, 0.3, 0.3, 1.0],
        )
        layout = finger_layout(d, gen.link_mass)
        parent_body = plant.world_body()
        for k, (lk, (X_PJ, X_CJ, X_LV, X_LG, M)) in enumerate(zip(layout, layout_frames(layout))):
            body = plant.AddRigidBody(lk.name, inst, M)
            parent = (
                parent_body.body_frame()
                if X_PJ is None
                else plant.AddFrame(
                    FixedOffsetFrame(
                        f"{d.name}_base" if k == 0 else f"link{k}_tip", parent_body.body_frame(), X_PJ, inst
                    )
                )
            )
            child = plant.AddFrame(FixedOffsetFrame(f"{lk.name}_joint", body.body_frame(), X_CJ, inst))
            joint = plant.AddJoint(RevoluteJoint(f"j{k + 1}", parent, child, [0.0, 0.0, 1.0]))
            joint.set_position_limits([lk.limits[0]], [lk.limits[1]])
            plant.AddJointActuator(f"j{k + 1}", joint)
            name, _, size, color = lk.visual
            plant.RegisterVisualGeometry(body, X_LV, Box(*size), name, color)
            if lk.collision:
                plant.RegisterCollisionGeometry(body, X_LG, Box(*lk.collision[1]), "pad", proximity(contact, mu_pad))
            parent_body = body
    return designs
