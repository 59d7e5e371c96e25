"""The Section X lift's scenario (models/scenarios/lift.yaml): `LiftScenario`,
read by the scenarios' loader (`scenario.load_scenario`: the safe YAML
loader, each field's type and range from rolldrake.inputs.limits (RANGES, CHOICES,
MAX_ENTRIES) and checked by the rules that need two fields
(`check_lift`); its grasp checked for the lift (`lift_grasp`) and the
fingers' starting posture (`lift_start`)."""

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

from rolldrake.analysis.grasp import Grasp, GraspError, load_grasp
from rolldrake.analysis.lift import fig3a_kind, object_contact_point
from rolldrake.inputs.paths import MODELS, resolve
from rolldrake.simulation.plant.lift_hand import (
    LiftFinger,
    LiftGeometryError,
    Table,
    check_clear,
    left_design,
    left_reach,
    mirror,
)
from rolldrake.simulation.plant.objects import ContactParameters
from rolldrake.simulation.scenario import ScenarioError, default_plant, load_scenario

DEFAULT_LIFT = MODELS / "scenarios" / "lift.yaml"


@dataclass
class LiftScenario:
    """The lift run (models/scenarios/lift.yaml): a grasp of the Fig. 3(a)
    kind, mirror-symmetric, whose discs rest on the table; the fingers and
    their constant torques; how the outcome is judged."""

    grasp: str = "package://rolldrake/grasps/lift.yaml"
    finger: LiftFinger = field(default_factory=LiftFinger)
    table: Table = field(default_factory=Table)
    contact: ContactParameters = field(default_factory=ContactParameters)
    gravity: list[float] = field(default_factory=lambda: [0.0, -9.81, 0.0])
    plant: MultibodyPlantConfig = field(default_factory=default_plant)
    duration: float = 2.0
    log_period: float = 0.005
    # lifted: both discs rose by at least lift_threshold radii, carry no table
    # force over the last rest_window s and move slower than rest_speed there
    lift_threshold: float = 1.0
    rest_speed: float = 0.001
    rest_window: float = 0.1
    # a disc farther than this from its start ends the run (diverged) [m]
    divergence_distance: float = 0.5
    # eq. 6 against the simulation: the objects' velocities are compared at this time [s]
    velocity_check_time: float = 0.05
    source: ClassVar[str] = "<lift scenario>"


def load_lift_scenario(path: str | Path | None = None) -> LiftScenario:
    """The lift scenario YAML (the default models/scenarios/lift.yaml),
    through the scenarios' loader; bad input is one line naming file and field."""
    sc = load_scenario(path if path is not None else DEFAULT_LIFT, schema=LiftScenario)
    check_lift(sc)
    return sc


def check_lift(sc: LiftScenario) -> None:
    """The rules that need two fields (the ranges are in rolldrake.inputs.limits)."""

    def fail(name, problem):
        raise ScenarioError(f"{sc.source}: {name}: {problem}")

    f = sc.finger
    n = len(f.link_lengths)
    if n < 3:
        fail("finger.link_lengths", f"the fingers need at least three links to envelope the cylinders, got {n}")
    if len(f.bends_deg) != n - 1:
        fail("finger.bends_deg", f"needs {n - 1} angles (one per joint after the first), got {len(f.bends_deg)}")
    if len(f.torques) != n:
        fail("finger.torques", f"needs {n} torques (one per joint), got {len(f.torques)}")
    if not f.contact_offset < f.link_lengths[-1]:
        fail(
            "finger.contact_offset",
            f"must lie on the distal link (0 .. {f.link_lengths[-1]} m), got {f.contact_offset}",
        )
    if len(sc.gravity) != 3:
        fail("gravity", f"expected 3 finite components, got {sc.gravity}")


def lift_grasp(sc: LiftScenario, friction: float | None = None) -> Grasp:
    """The scenario's grasp, checked: of the Fig. 3(a) kind, mirror-symmetric
    (equal radii, centres level, contact angles mirrored), object 0 on the
    left; with `friction`, every contact's coefficient replaced."""
    where = f"{sc.source}: grasp: {sc.grasp}"
    try:
        grasp = load_grasp(resolve(sc.grasp))
    except GraspError as e:
        raise ScenarioError(f"{sc.source}: grasp: {e}") from None
    why = fig3a_kind(grasp)
    if why:
        raise ScenarioError(f"{where}: the lift needs a grasp of the Fig. 3(a) kind: {why}")
    a, b = grasp.objects
    fa = next(fc for fc in grasp.finger_contacts if fc.object == 0)
    fb = next(fc for fc in grasp.finger_contacts if fc.object == 1)

    def ang(fc):
        return np.degrees(np.arctan2(fc.direction[1], fc.direction[0]))

    sym = (
        a.position[0] < b.position[0]
        and np.isclose(a.radius, b.radius)
        and np.isclose(a.position[1], b.position[1])
        and np.isclose((ang(fa) + ang(fb) - 180.0 + 180.0) % 360.0 - 180.0, 0.0, atol=1e-6)
    )
    if not sym:
        raise ScenarioError(
            f"{where}: the lift needs mirror-symmetric discs (equal radii, centres level, the first on the left, "
            "contact angles alpha and 180 - alpha)"
        )
    if friction is not None:
        grasp = dataclasses.replace(
            grasp,
            finger_contacts=tuple(dataclasses.replace(fc, friction=friction) for fc in grasp.finger_contacts),
            object_contacts=tuple(dataclasses.replace(oc, friction=friction) for oc in grasp.object_contacts),
        )
    return grasp


def contact_angle(grasp: Grasp) -> float:
    """alpha [deg]: the left finger's contact angle on the left disc, in (90, 270)."""
    fc = next(fc for fc in grasp.finger_contacts if fc.object == 0)
    return float(np.degrees(np.arctan2(fc.direction[1], fc.direction[0])) % 360.0)


def lift_start(sc: LiftScenario, alpha_deg: float | None = None, friction: float | None = None) -> tuple:
    """The checked grasp, the start angle alpha [deg], and per finger its
    design posture (which fixes its base) and its starting posture
    (ScenarioError, one line, when the fingers cannot take it)."""
    grasp = lift_grasp(sc, friction)
    alpha0 = contact_angle(grasp)
    alpha = alpha0 if alpha_deg is None else float(alpha_deg)
    left = grasp.objects[0]
    R = left.radius
    x_mid = object_contact_point(grasp)[0]
    table_top = float(min(o.position[1] - o.radius for o in grasp.objects))
    spec = sc.finger
    design = left_design(left.position, R, np.radians(alpha0), spec)
    try:
        pose_l = left_reach(design.o[0], design, left.position, R, np.radians(alpha), spec)
        order = {fc.object: fc.finger for fc in grasp.finger_contacts}
        poses = {order[0]: pose_l, order[1]: mirror(pose_l, x_mid)}
        designs = {order[0]: design, order[1]: mirror(design, x_mid)}
        for name, own in ((order[0], 0), (order[1], 1)):
            check_clear(poses[name], spec, grasp, own, table_top, name)
    except LiftGeometryError as e:
        raise ScenarioError(f"{sc.source}: finger: start at alpha = {alpha:g} deg: {e}") from None
    return grasp, alpha, designs, poses
