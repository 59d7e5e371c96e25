"""Tracking scenarios: typed dataclasses loaded from `models/scenarios/*.yaml`
with Drake's `yaml_load_typed` (a `MultibodyPlantConfig` inside)."""


from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

MODELS = Path(__file__).resolve().parents[1] / "models"
DEFAULT_SCENARIO = MODELS / "scenarios" / "fig6.yaml"


class ScenarioError(ValueError):
    """A scenario file is invalid; the message is one line: 'FILE: FIELD: problem'."""


@dataclass
class InternalForce:
    """The internal-force command f_int = N_B k_B of eq. 25 (docs/assumptions.md).

    mode "qp": every `period` s a QP (MathematicalProgram) picks the smallest
    internal force that keeps every finger contact and, through eq. 11, every
    contact between objects at least `min_normal` N deep and inside the cone
    of friction `friction_margin * mu`. mode "none": k_B = 0, the paper's k_d = 0.
    """

    mode: str = "qp"
    min_normal: float = 4.0
    friction_margin: float = 0.6
    period: float = 0.02


def _default_plant() -> MultibodyPlantConfig:
    # contact results on demand (only the contact monitor reads them, at log times), not at every step
    return MultibodyPlantConfig(
        time_step=0.001, contact_model="point", discrete_contact_approximation="sap", use_sampled_output_ports=False
    )


@dataclass
class Scenario:
    """The Fig. 6 tracking run and its variations (defaults = the paper's)."""

    grasp: str = "package://rolldrake/grasps/fig3c.yaml"
    hand: str = "package://rolldrake/hand_fig3c.sdf"
    object_model: str = "package://rolldrake/disc.sdf"
    # zeta_d(t): the nominal zeta of the grasp file, y_B2 rising by `rise`
    # over `rise_time` (minimum-jerk); the run starts at zeta_d(0) + initial_error.
    initial_error: list[float] = field(default_factory=lambda: [0.004, -0.004, 0.04, 0.004])
    rise: float = 0.01
    rise_time: float = 1.0
    duration: float = 1.0
    kp: list[float] = field(default_factory=lambda: [1000.0] * 4)
    kv: list[float] = field(default_factory=lambda: [20.0] * 4)
    internal_force: InternalForce = field(default_factory=InternalForce)
    gravity: list[float] = field(default_factory=lambda: [0.0, -9.81, 0.0])
    plant: MultibodyPlantConfig = field(default_factory=_default_plant)
    # 0: eq. 25 is evaluated at every plant step (no delay); > 0: sampled
    # every control_period s and held
    control_period: float = 0.004
    log_period: float = 0.008
    # a run fails (non-zero exit) when a contact carries no force, slips
    # faster than this, or a zeta error exceeds divergence_error
    slip_threshold: float = 0.01
    divergence_error: float = 0.05
    # contacts are established during the first settle_time s (the squeeze
    # presses the pads in); losses and slip are judged after it
    settle_time: float = 0.02


def load_scenario(path: str | Path | None = None, contact_model: str | None = None) -> Scenario:
    """Load a scenario YAML (the default Fig. 6 run when path is None)."""
    path = Path(path) if path is not None else DEFAULT_SCENARIO
    if not path.is_file():
        raise ScenarioError(f"{path}: cannot read file")
    try:
        sc = yaml_load_typed(schema=Scenario, filename=str(path), defaults=Scenario())
    except RuntimeError as e:
        msg = " ".join(str(e).split())
        raise ScenarioError(f"{path}: {msg}") from None
    if contact_model is not None:
        sc.plant.contact_model = contact_model
    _validate(sc, path)
    sc.source = str(path)  # not a YAML field: names the file in later errors
    return sc


def _validate(sc: Scenario, path: Path) -> None:
    def fail(field_name, problem):
        raise ScenarioError(f"{path}: {field_name}: {problem}")

    import math

    for name in ("initial_error", "kp", "kv"):
        v = getattr(sc, name)
        if len(v) != 4:
            fail(name, f"expected 4 components (one per zeta), got {len(v)}")
        if not all(math.isfinite(x) for x in v):
            fail(name, "must be finite")
    for name in ("kp", "kv"):
        if any(x < 0 for x in getattr(sc, name)):
            fail(name, "gains must be non-negative")
    for name in ("rise_time", "duration", "log_period", "slip_threshold", "divergence_error", "settle_time"):
        x = getattr(sc, name)
        if not (math.isfinite(x) and x > 0):
            fail(name, f"must be positive, got {x}")
    if not math.isfinite(sc.rise):
        fail("rise", "must be finite")
    if len(sc.gravity) != 3:
        fail("gravity", f"expected 3 components, got {len(sc.gravity)}")
    if sc.plant.contact_model not in ("point", "hydroelastic", "hydroelastic_with_fallback"):
        fail("plant.contact_model", f"must be point or hydroelastic, got {sc.plant.contact_model!r}")
    if not (math.isfinite(sc.control_period) and sc.control_period >= 0):
        fail("control_period", f"must be >= 0, got {sc.control_period}")
    if not sc.plant.time_step > 0:
        fail("plant.time_step", "the tracking run needs a discrete plant (time_step > 0)")
    f = sc.internal_force
    if f.mode not in ("qp", "none"):
        fail("internal_force.mode", f"must be qp or none, got {f.mode!r}")
    if not (0 < f.friction_margin <= 1):
        fail("internal_force.friction_margin", "must be in (0, 1]")
    if not f.min_normal >= 0 or not f.period > 0:
        fail("internal_force", "min_normal must be >= 0 and period > 0")
    if sc.control_period > 0:
        k = f.period / sc.control_period
        if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
            fail("internal_force.period", f"must be a multiple of control_period ({sc.control_period}), got {f.period}")
