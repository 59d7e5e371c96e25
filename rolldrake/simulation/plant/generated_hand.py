"""A hand made for a grasp: one planar finger per finger contact, designed
by `hand_design.design_hand` (base, link lengths, pad and nominal posture
chosen for clearance, conditioning of J_F and joint limits over the motion,
docs/decisions/hand-design.md) and built with the plant's API from the
grasp's numbers (`add_generated_hand`)."""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, RotationalInertia, SpatialInertia

from rolldrake.analysis.grasp import Grasp
from rolldrake.inputs.errors import InputError
from rolldrake.simulation.plant.geometry import pose
from rolldrake.simulation.plant.hand import HandError
from rolldrake.simulation.plant.hand_design import (
    LIMIT_SPAN,
    LINK_COLOR,
    PAD_COLOR,
    FingerDesign,
    GeneratedHand,
    Motion,
)
from rolldrake.simulation.plant.hand_search import design_hand, hand_measures, hand_score
from rolldrake.simulation.plant.initial import object_poses
from rolldrake.simulation.plant.objects import (
    ContactParameters,
    combined_friction,
    object_friction,
    pad_friction_for,
    proximity,
)
from rolldrake.simulation.plant.sdf_pose import GzPose, planar_pose, resolve, root_pose
from rolldrake.simulation.plant.workspace import finger_path, motion_samples, zeta_desired

__all__ = [
    "GeneratedHand",
    "FingerDesign",
    "LinkLayout",
    "Motion",
    "add_generated_hand",
    "design_for",
    "design_hand",
    "finger_layout",
    "hand_measures",
    "layout_frames",
    "pad_friction",
]


def pad_friction(d: FingerDesign, fc, mu_o: float) -> float:
    """The pad's coefficient combining with the objects' mu_o to the contact's; HandError when none does."""
    mu_pad = pad_friction_for(fc.friction, mu_o)
    if not (mu_pad > 0 and np.isclose(combined_friction(mu_pad, mu_o), fc.friction)):
        raise HandError(
            f"finger {d.name}: friction {fc.friction} cannot be reached with objects of friction {mu_o} (needs < "
            f"{2 * mu_o:g})"
        )
    return mu_pad


@dataclass(frozen=True)
class LinkLayout:
    """One link of a designed finger as both builds use it (`finger_layout`):
    its `<pose>` (x, y, yaw) relative to the previous link (the model frame
    for link 1), its joint's pose (x, y, yaw) in the link (None: the link
    frame), joint limits, the inertia's centre (x, y) and moments about it,
    the visuals (name, centre, box size, colour) and the pad's collision box
    (centre, size; None but on the distal link)."""

    name: str
    pose: tuple[float, float, float]
    joint_pose: tuple[float, float, float] | None
    limits: tuple[float, float]
    mass: float
    centre: tuple[float, float]
    moments: tuple[float, float, float]
    visuals: tuple[tuple[str, tuple[float, float], tuple[float, float, float], list[float]], ...]
    collision: tuple[tuple[float, float], tuple[float, float, float]] | None


def finger_layout(d: FingerDesign, link_mass: float) -> list[LinkLayout]:
    """The numbers of finger d's links that `add_generated_hand` builds the
    plant from and `hand_file.hand_sdf` writes (docs/decisions/hand-file-round-trip.md):
    proximal link frames at their joint with x along the link; the distal
    link's frame is the pad frame, its joint `stem` behind the contact with x
    along the stem towards the pad (pose (contact, -stem, pi/2) in the pad
    frame, so the pad frame sits at (stem, contact, -pi/2) from the previous
    link's tip); its inertia is the pad's box, its visuals the pad and the stem."""
    s, depth = len(d.q), d.thickness
    links = []
    for k in range(s):
        distal = k == s - 1
        Lk = d.pad_length if distal else float(d.lengths[k])
        w = d.pad_width if distal else d.link_width
        if k == 0:  # joint 1 at the base, at zero joint angle
            pose = (float(d.o[0][0]), float(d.o[0][1]), float(d.a[0] - d.q[0]))
        elif distal:
            pose = (float(d.lengths[k - 1] + d.stem), float(d.contact), -np.pi / 2)
        else:
            pose = (float(d.lengths[k - 1]), 0.0, 0.0)
        I_ = SpatialInertia.SolidBoxWithMass(link_mass, Lk, w, depth).CalcRotationalInertia().get_moments()
        if distal:
            stem = max(d.stem - d.pad_depth, 1e-6)  # from the joint to the back of the pad's box
            visuals = (
                ("pad_visual", (Lk / 2, -w / 2), (Lk, w, 1.5 * depth), PAD_COLOR),
                ("stem_visual", (d.contact, -d.pad_depth - stem / 2), (d.link_width, stem, depth), LINK_COLOR),
            )
        else:
            visuals = ((f"link{k + 1}_visual", (Lk / 2, 0.0), (Lk, w, depth), LINK_COLOR),)
        links.append(
            LinkLayout(
                name=f"link{k + 1}",
                pose=pose,
                joint_pose=(float(d.contact), float(-d.stem), np.pi / 2) if distal else None,
                limits=(float(d.q[k] - LIMIT_SPAN), float(d.q[k] + LIMIT_SPAN)),
                mass=link_mass,
                centre=(Lk / 2, -w / 2 if distal else 0.0),
                moments=tuple(float(m) for m in I_),
                visuals=visuals,
                collision=((Lk / 2, -d.pad_depth / 2), (Lk, d.pad_depth, 1.5 * depth)) if distal else None,
            )
        )
    return links


def layout_frames(links: list[LinkLayout]):
    """Per link, (X_PJ, X_CJ, X_LVs, X_LG, M_BBo_B) as Drake's SDFormat parser
    computes them from the file `hand_file.hand_sdf` writes (`sdf_pose`): the
    joint frame on the parent (on the world for joint 1; None: the parent's
    body frame), on the child, the visuals' and the collision's poses in the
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
        X_LVs = [(in_link * planar_pose(*v[1])).rigid_transform() for v in lk.visuals]
        X_LG = (in_link * planar_pose(*lk.collision[0])).rigid_transform() if lk.collision else None
        out.append((X_PJ, X_CJ, X_LVs, X_LG, M))
        edges = link
    return out


def add_generated_hand(
    plant, grasp: Grasp, designs: list[FingerDesign], gen: GeneratedHand, contact: ContactParameters
):
    """Add the designed fingers (`design_for`) to the plant: model instance `hand::<finger>`,
    revolute joints j1..js about z with actuators (limits nominal +-
    LIMIT_SPAN, no default angle: the file cannot hold one), links with box
    visuals (the distal link: the pad and its stem; its inertia is the pad's
    box), the pad (the distal link's only collision geometry) with the
    friction that combines with the objects' to the grasp's coefficient.
    Frames and inertias are those the hand's SDF file parses to (`layout_frames`)."""
    mu_o = object_friction(grasp)
    for d, fc in zip(designs, grasp.finger_contacts):
        inst = plant.AddModelInstance(f"hand::{d.name}")
        mu_pad = pad_friction(d, fc, mu_o)
        plant.RegisterVisualGeometry(
            plant.world_body(),
            pose(d.o[0], 0.0),
            Cylinder(1.5 * d.link_width, 1.5 * d.thickness),
            f"{d.name}_base_visual",
            [0.3, 0.3, 0.3, 1.0],
        )
        layout = finger_layout(d, gen.link_mass)
        parent_body = plant.world_body()
        for k, (lk, (X_PJ, X_CJ, X_LVs, X_LG, M)) in enumerate(zip(layout, layout_frames(layout))):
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
            for (name, _, size, color), X_LV in zip(lk.visuals, X_LVs):
                plant.RegisterVisualGeometry(body, X_LV, Box(*size), name, color)
            if lk.collision:
                plant.RegisterCollisionGeometry(body, X_LG, Box(*lk.collision[1]), "pad", proximity(contact, mu_pad))
            parent_body = body
    return designs


#: Samples of each move in the motion a hand is designed for (`workspace.motion_samples`' per_move).
DESIGN_PER_MOVE = 4


def rolled(grasp: Grasp, p_B: np.ndarray, zetas, zeta_nominal, B, zeta) -> np.ndarray:
    """p_B (K x 3m) with each object angle that is not a zeta component
    turned as the rolling between the objects turns it, to first order:
    phi = phi_0 + (B (zeta - zeta_nominal))_phi (eq. 6, p_B-dot = B zeta-dot).
    The placement (`initial.object_poses`) keeps those angles where they
    were, but a disc rolling on another turns (measured on the set's set01:
    free angles of -0.070 and +0.088 rad after a 2 mm move of B1.x), and the
    pads are sized for the contact's travel that turning gives."""
    if B is None:
        return p_B
    out = np.array(p_B, float)
    dz = np.atleast_2d(np.asarray(zetas, float) - np.asarray(zeta_nominal, float))
    for i, o in enumerate(grasp.objects):
        if f"{o.name}.phi" not in zeta:
            out[:, 3 * i + 2] += dz @ np.asarray(B)[3 * i + 2]
    return out


def envelope_motion(grasp: Grasp, gen: GeneratedHand, zeta, zeta_nominal, B=None) -> Motion:
    """The default motion: from the grasp's own poses, each zeta component in
    turn to +envelope and to -envelope (envelope_position for x and y,
    envelope_angle for phi), the objects placed by `initial.object_poses`
    (the rolling contacts make each posture a function of the poses alone,
    so the returns to the start add nothing)."""
    zeta_nominal = np.asarray(zeta_nominal, float)
    targets = [zeta_nominal]
    for c, name in enumerate(zeta):
        step = np.zeros(len(zeta))
        step[c] = gen.envelope_angle if name.endswith(".phi") else gen.envelope_position
        targets += [zeta_nominal + step, zeta_nominal - step]
    try:
        p_B = np.array([object_poses(grasp, tuple(zeta), t) for t in targets])
    except InputError as e:
        raise HandError(f"the design envelope cannot be reached: {e}") from None
    return Motion(rolled(grasp, p_B, targets, zeta_nominal, B, zeta), finger_path)


def scenario_motion(grasp: Grasp, zeta, zeta_nominal, moves, duration: float, initial_error=None) -> Motion:
    """The scenario's motion: from its start (zeta_d(0) + initial_error)
    along its moves (`workspace.motion_samples`, whose `rolled_poses` already
    turns the free object angles by the rolling between the objects, exactly:
    `rolled` is not applied again; it was, and doubled those angles, measured
    on the set's set24: B2's free angle reached +-0.21 rad for +-0.10)."""
    try:
        t, p_B = motion_samples(grasp, tuple(zeta), zeta_nominal, moves, duration, per_move=DESIGN_PER_MOVE)
        if initial_error:
            err = np.array([initial_error.get(z, 0.0) for z in zeta])
            start = zeta_desired(zeta_nominal, tuple(zeta), moves, 0.0) + err
            p_B = np.vstack([object_poses(grasp, tuple(zeta), start), p_B])
    except InputError as e:
        raise HandError(f"the scenario's motion cannot be reached: {e}") from None
    return Motion(p_B, finger_path)


_MEMO: dict = {}


def design_for(
    grasp: Grasp, gen: GeneratedHand, zeta, zeta_nominal, moves=(), duration=1.0, initial_error=None, B=None
):
    """The hand a run uses: designed for the default envelope (`envelope_motion`,
    the hand `rolldrake hand` writes) unless the scenario's own motion
    (moves, initial error) fails with it (`hand_design.hand_score` < 1); then
    designed for the scenario's motion followed by the envelope. B (eq. 6)
    turns the free object angles (`rolled`). The last few
    answers are remembered (a run's diagram and its caller ask for the same hand)."""
    key = repr((grasp.objects, grasp.finger_contacts, gen, tuple(zeta), list(moves), duration, initial_error))
    if key not in _MEMO:
        if len(_MEMO) >= 8:
            _MEMO.pop(next(iter(_MEMO)))
        _MEMO[key] = _design_for(grasp, gen, zeta, zeta_nominal, moves, duration, initial_error, B)
    return _MEMO[key]


def _design_for(grasp, gen, zeta, zeta_nominal, moves, duration, initial_error, B):
    env = envelope_motion(grasp, gen, zeta, zeta_nominal, B)
    if not moves and not initial_error:
        return design_hand(grasp, gen, env)
    scen = scenario_motion(grasp, zeta, zeta_nominal, moves, duration, initial_error)
    try:
        designs = design_hand(grasp, gen, env)
        if hand_score(designs, grasp, gen, scen) >= 1.0:
            return designs
    except HandError:
        pass
    return design_hand(grasp, gen, Motion(np.vstack([scen.p_B, env.p_B]), finger_path))
