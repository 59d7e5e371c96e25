"""A hand made for a grasp: one planar finger per finger contact, designed
by `hand_design.design_hand` (base, link lengths, pad and nominal posture
chosen for clearance, conditioning of J_F and joint limits over the motion,
docs/decisions/hand-design.md) and built with the plant's API from the
grasp's numbers (`add_generated_hand`)."""

import numpy as np
from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, SpatialInertia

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
from rolldrake.simulation.plant.workspace import finger_path, motion_samples, zeta_desired

__all__ = [
    "GeneratedHand",
    "FingerDesign",
    "Motion",
    "add_generated_hand",
    "design_for",
    "design_hand",
    "hand_measures",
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


def link_geometry(d: FingerDesign, k: int):
    """Link k's length, width (in the plane) and the pose of its box centre in its body frame."""
    distal = k == len(d.q) - 1
    Lk = d.pad_length if distal else d.lengths[k]
    w = d.pad_width if distal else d.link_width
    return Lk, w, RigidTransform([Lk / 2, -w / 2 if distal else 0.0, 0.0])


def distal_joint_pose(d: FingerDesign) -> RigidTransform:
    """The distal joint's frame in the pad frame: `stem` behind the contact, x along the stem towards the pad."""
    return pose([d.contact, -d.stem], np.pi / 2)


def stem_geometry(d: FingerDesign):
    """The stem's visual box (length from the joint to the back of the pad's box) and its centre in the pad frame."""
    length = max(d.stem - d.pad_depth, 1e-6)
    return (d.link_width, length), RigidTransform([d.contact, -d.pad_depth - length / 2, 0.0])


def add_generated_hand(
    plant, grasp: Grasp, designs: list[FingerDesign], gen: GeneratedHand, contact: ContactParameters
):
    """Add the designed fingers (`design_for`) to the plant: model instance `hand::<finger>`,
    revolute joints j1..js about z with actuators (limits nominal +-
    LIMIT_SPAN), links with box visuals (the distal link: the pad and its
    stem; its inertia is the pad's box), the pad (the distal link's only
    collision geometry) with the friction that combines with the objects' to
    the grasp's coefficient."""
    mu_o = object_friction(grasp)
    for d, fc in zip(designs, grasp.finger_contacts):
        inst = plant.AddModelInstance(f"hand::{d.name}")
        s, depth = len(d.q), d.thickness
        mu_pad = pad_friction(d, fc, mu_o)
        parent = plant.AddFrame(
            FixedOffsetFrame(f"{d.name}_base", plant.world_frame(), pose(d.o[0], d.a[0] - d.q[0]), inst)
        )
        plant.RegisterVisualGeometry(
            plant.world_body(),
            pose(d.o[0], 0.0),
            Cylinder(1.5 * d.link_width, 1.5 * depth),
            f"{d.name}_base_visual",
            [0.3, 0.3, 0.3, 1.0],
        )
        for k in range(s):
            distal = k == s - 1
            Lk, w, centre = link_geometry(d, k)
            inertia = SpatialInertia.SolidBoxWithMass(gen.link_mass, Lk, w, depth).Shift(-centre.translation())
            body = plant.AddRigidBody(f"link{k + 1}", inst, inertia)
            # link frames sit at their joint, x along the link; the distal one is the pad frame
            X_body_joint = distal_joint_pose(d) if distal else RigidTransform()
            child = plant.AddFrame(FixedOffsetFrame(f"link{k + 1}_joint", body.body_frame(), X_body_joint, inst))
            joint = plant.AddJoint(RevoluteJoint(f"j{k + 1}", parent, child, [0.0, 0.0, 1.0]))
            joint.set_position_limits([d.q[k] - LIMIT_SPAN], [d.q[k] + LIMIT_SPAN])
            joint.set_default_angle(d.q[k])
            plant.AddJointActuator(f"j{k + 1}", joint)
            if distal:
                plant.RegisterVisualGeometry(body, centre, Box(Lk, w, 1.5 * depth), "pad_visual", PAD_COLOR)
                (sw, sl), X_stem = stem_geometry(d)
                plant.RegisterVisualGeometry(body, X_stem, Box(sw, sl, depth), "stem_visual", LINK_COLOR)
                behind = RigidTransform([Lk / 2, -d.pad_depth / 2, 0.0])
                plant.RegisterCollisionGeometry(
                    body, behind, Box(Lk, d.pad_depth, 1.5 * depth), "pad", proximity(contact, mu_pad)
                )
            else:
                plant.RegisterVisualGeometry(body, centre, Box(Lk, w, depth), f"link{k + 1}_visual", LINK_COLOR)
                parent = plant.AddFrame(
                    FixedOffsetFrame(f"link{k + 1}_tip", body.body_frame(), RigidTransform([Lk, 0.0, 0.0]), inst)
                )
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


def scenario_motion(grasp: Grasp, zeta, zeta_nominal, moves, duration: float, initial_error=None, B=None) -> Motion:
    """The scenario's motion: from its start (zeta_d(0) + initial_error)
    along its moves (`workspace.motion_samples`)."""
    try:
        t, p_B = motion_samples(grasp, tuple(zeta), zeta_nominal, moves, duration, per_move=DESIGN_PER_MOVE)
        zetas = [zeta_desired(zeta_nominal, tuple(zeta), moves, tk) for tk in t]
        if initial_error:
            err = np.array([initial_error.get(z, 0.0) for z in zeta])
            start = zeta_desired(zeta_nominal, tuple(zeta), moves, 0.0) + err
            p_B = np.vstack([object_poses(grasp, tuple(zeta), start), p_B])
            zetas = [start, *zetas]
    except InputError as e:
        raise HandError(f"the scenario's motion cannot be reached: {e}") from None
    return Motion(rolled(grasp, p_B, zetas, zeta_nominal, B, zeta), finger_path)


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
    scen = scenario_motion(grasp, zeta, zeta_nominal, moves, duration, initial_error, B)
    try:
        designs = design_hand(grasp, gen, env)
        if hand_score(designs, grasp, gen, scen) >= 1.0:
            return designs
    except HandError:
        pass
    return design_hand(grasp, gen, Motion(np.vstack([scen.p_B, env.p_B]), finger_path))
