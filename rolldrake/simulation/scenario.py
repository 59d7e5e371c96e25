"""Tracking scenarios: typed dataclasses loaded from YAML with Drake's
`yaml_load_typed` (a `MultibodyPlantConfig` inside). `models/scenarios/fig6.yaml`
is the Fig. 6 run; `Scenario()`'s defaults are a plain start for any grasp
(no move, no initial error, a hand generated for the grasp)."""


import math
import types
from dataclasses import dataclass, field
from typing import ClassVar
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from ..paths import MODELS
from .generated_hand import GeneratedHand
from .objects import ContactParameters

DEFAULT_SCENARIO = MODELS / "scenarios" / "fig6.yaml"


class ScenarioError(ValueError):
    """A scenario is invalid; the message is one line: 'FILE: FIELD: problem'."""


@dataclass
class Move:
    """zeta component `zeta` (a name `analyze` prints, e.g. right.y) moves by
    `delta` (m or rad) from `start` to `end` [s] along a minimum-jerk profile."""

    zeta: str = ""
    delta: float = 0.0
    start: float = 0.0
    end: float = 1.0


@dataclass
class Gains:
    kp: float = 1000.0
    kv: float = 20.0


#: The squeeze's default least normal force per kg of the heaviest object:
#: a delayed or compliant contact turns the squeeze into an error force that
#: grows like f_n / (m R), so it scales with the objects (docs/assumptions.md,
#: "No sampling by default for other grasps").
MIN_NORMAL_PER_KG = 4.0


@dataclass
class InternalForce:
    """The internal-force command f_int = N_B k_B of eq. 25 (docs/assumptions.md).

    mode "qp": every `period` s a QP (compiled, simulation/qp.py) picks the smallest
    internal force that keeps every finger contact and, through eq. 11, every
    contact between objects at least `min_normal` N deep and inside the cone
    of friction `friction_margin * mu`. mode "none": k_B = 0, the paper's k_d = 0.
    min_normal left out: MIN_NORMAL_PER_KG times the heaviest object's mass
    (`min_normal_for`; 4 N for Fig. 3(c)'s 1 kg discs).
    """

    mode: str = "qp"
    min_normal: float | None = None
    friction_margin: float = 0.6
    period: float = 0.02
    # the QP's cost: |k_B|^2 + tangential_weight * (sum of the squared tangential forces of every
    # contact); 0 gives the smallest squeeze. Under SAP's regularized friction a contact creeps in
    # proportion to its tangential force (docs/assumptions.md, "Long runs").
    tangential_weight: float = 1.0e4

    def min_normal_for(self, grasp) -> float:
        """The squeeze's least normal force [N] for this grasp."""
        if self.min_normal is not None:
            return float(self.min_normal)
        return MIN_NORMAL_PER_KG * max(o.mass for o in grasp.objects)


@dataclass
class SelfMotion:
    """Redundant fingers (more joints than the two contact constraints): a PD
    towards the starting posture, kp [1/s^2], kv [1/s] (critically damped,
    100 rad/s), acting only in the null space of J_F^T (eq. 25,
    docs/assumptions.md: with light links much lower gains let the pads roll
    away under load)."""

    kp: float = 10000.0
    kv: float = 200.0


def default_plant() -> MultibodyPlantConfig:
    # contact results on demand (only the contact monitor reads them, at log times), not at every step;
    # SAP's near-rigid regularization 10 times below Drake's default (docs/assumptions.md: with the
    # default the light fingers' contacts creep, about 0.5 mm/s under load)
    return MultibodyPlantConfig(
        time_step=0.001, contact_model="point", discrete_contact_approximation="sap", use_sampled_output_ports=False,
        sap_near_rigid_threshold=0.1,
    )  # fmt: skip


@dataclass
class Scenario:
    """A tracking run: a grasp, a hand, zeta_d as moves from the grasp's own
    configuration, the run starting at zeta_d(0) + initial_error."""

    grasp: str = "package://rolldrake/grasps/fig3c.yaml"
    # an SDF hand file (package:// URL or path); "" makes one for the grasp (generated_hand)
    hand: str = ""
    generated_hand: GeneratedHand = field(default_factory=GeneratedHand)
    moves: list[Move] = field(default_factory=list)
    initial_error: dict[str, float] = field(default_factory=dict)
    duration: float = 1.0
    kp: float = 1000.0
    kv: float = 20.0
    gains: dict[str, Gains] = field(default_factory=dict)  # per zeta component, overriding kp, kv
    self_motion: SelfMotion = field(default_factory=SelfMotion)
    internal_force: InternalForce = field(default_factory=InternalForce)
    contact: ContactParameters = field(default_factory=ContactParameters)
    gravity: list[float] = field(default_factory=lambda: [0.0, -9.81, 0.0])
    plant: MultibodyPlantConfig = field(default_factory=default_plant)
    # 0: eq. 25 is evaluated at every plant step (no delay); > 0: sampled
    # every control_period s and held. 0 by default, for any grasp: small,
    # light objects diverge with even a one-step delay (docs/assumptions.md,
    # "Sampling"); models/scenarios/fig6.yaml samples at 250 Hz
    control_period: float = 0.0
    log_period: float = 0.008
    # a run fails (non-zero exit) when a contact carries no force, slips
    # faster than this, or a zeta error exceeds divergence_error
    slip_threshold: float = 0.01
    divergence_error: float = 0.05
    # contacts are established during the first settle_time s (the squeeze
    # presses the pads in); losses and slip are judged after it
    settle_time: float = 0.02
    # not YAML fields: name the file in later errors, or the command-line flag
    # that set a field ({"hand": "--hand"}; `field_name`)
    source: ClassVar[str] = "<scenario>"
    flags: ClassVar[dict[str, str]] = {}


#: Ranges of the scenario's numbers: path pattern -> (lo, hi, lo excluded);
#: "*" is any mapping key, "[]" any list entry (docs/assumptions.md, "Input limits").
MAX_DURATION = 1.0e5  # s
MAX_TIME_STEP = 0.01  # s: coarser plant steps cannot resolve the contacts of these light fingers
RANGES = {
    "duration": (0.0, MAX_DURATION, True),
    "kp": (0.0, 1e7, False), "kv": (0.0, 1e5, False),
    "gains.*.kp": (0.0, 1e7, False), "gains.*.kv": (0.0, 1e5, False),
    "self_motion.kp": (0.0, 1e9, False), "self_motion.kv": (0.0, 1e6, False),
    "internal_force.min_normal": (0.0, 1e4, False),
    "internal_force.friction_margin": (0.0, 1.0, True),
    "internal_force.period": (0.0, 10.0, True),
    "internal_force.tangential_weight": (0.0, 1e9, False),
    "contact.point_stiffness": (0.0, 1e10, True),
    "contact.hunt_crossley_dissipation": (0.0, 1e4, True),
    "contact.hydroelastic_modulus": (0.0, 1e12, True),
    "contact.mesh_resolution": (0.0, 10.0, True),
    "gravity[]": (-1e3, 1e3, False),
    "control_period": (0.0, 1.0, False),
    "log_period": (0.0, 10.0, True),
    "slip_threshold": (0.0, 100.0, True),
    "divergence_error": (0.0, 100.0, True),
    "settle_time": (0.0, MAX_DURATION, True),
    "moves[].delta": (-10.0, 10.0, False),
    "moves[].start": (0.0, MAX_DURATION, False),
    "moves[].end": (0.0, MAX_DURATION, False),
    "initial_error.*": (-1.0, 1.0, False),
    "generated_hand.joints": (2, 10, False),
    "generated_hand.link_mass": (0.0, 100.0, True),
    "generated_hand.link_ratio": (0.0, 100.0, True),
    "generated_hand.pad_ratio": (0.0, 100.0, True),
    "generated_hand.clearance": (0.0, 10.0, True),
    "generated_hand.bends[]": (0.0, 180.0, True),
    "plant.time_step": (0.0, MAX_TIME_STEP, True),
    "plant.penetration_allowance": (0.0, 1.0, True),
    "plant.stiction_tolerance": (0.0, 1.0, True),
    "plant.sap_near_rigid_threshold": (0.0, 1.0, False),
}  # fmt: skip
CHOICES = {
    "plant.contact_model": ("point", "hydroelastic", "hydroelastic_with_fallback"),
    "plant.discrete_contact_approximation": ("", "tamsi", "sap", "similar", "lagged"),
    "plant.contact_surface_representation": ("triangle", "polygon"),
    "internal_force.mode": ("qp", "none"),
}
MAX_ENTRIES = {"moves": 1000, "generated_hand.bends": 20, "gains": 1000, "initial_error": 1000}


def _fields(schema) -> list[tuple[str, object]]:
    """(name, type) of a dataclass or of a pybind config class (MultibodyPlantConfig)."""
    import dataclasses
    import typing

    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return [(f.name, hints[f.name]) for f in dataclasses.fields(schema)]
    return [(f.name, f.type) for f in schema.__fields__]


def field_name(sc: Scenario, name: str) -> str:
    """How an error names scenario field `name`: the flag that set it, else 'FILE: name'."""
    return sc.flags.get(name) or f"{sc.source}: {name}"


def check_flag(flag: str, key: str, value: float) -> None:
    """A command-line value overriding scenario field `key` is in the field's
    range (RANGES); ScenarioError naming the flag otherwise."""
    lo, hi, lo_open = RANGES[key]
    unit = " s" if key == "duration" else ""
    if not (math.isfinite(value) and (lo < value if lo_open else lo <= value) and value <= hi):
        raise ScenarioError(f"{flag}: must be {'>' if lo_open else '>='} {lo:g} and <= {hi:g}{unit}, got {value:g}")


def _optional(schema) -> tuple[object, bool]:
    """(X, True) for a field typed `X | None`, else (schema, False)."""
    import typing

    args = typing.get_args(schema)
    if typing.get_origin(schema) is types.UnionType and type(None) in args:
        (inner,) = (a for a in args if a is not type(None))
        return inner, True
    return schema, False


def check_data(data, schema, source: str, where: str = "", pattern: str = "") -> None:
    """The plain YAML data of a scenario (or part of one) has the schema's
    fields, each of its type and in its range (RANGES, CHOICES, MAX_ENTRIES);
    raises ScenarioError 'FILE: FIELD: problem' otherwise."""
    import typing

    from ..inputs import brief, join

    def fail(problem):
        raise ScenarioError(f"{source}: {where or '(top level)'}: {problem}")

    schema, optional = _optional(schema)
    if optional and data is None:  # X | None: null, or an X
        return
    origin = typing.get_origin(schema)
    if schema is float or schema is int:
        if isinstance(value := data, bool) or not isinstance(value, (int, float)) or (schema is int and not isinstance(value, int)):
            fail(f"expected {'an integer' if schema is int else 'a number'}, got {brief(value)}")
        try:
            x = float(value)
        except OverflowError:
            fail(f"number out of range, got {brief(value)}")
        if not math.isfinite(x):
            fail(f"must be finite, got {brief(value)}")
        lo, hi, open_lo = RANGES.get(pattern, (-1e12, 1e12, False))
        if x < lo or (open_lo and x == lo) or x > hi:
            fail(f"must be {'>' if open_lo else '>='} {lo:g} and <= {hi:g}, got {x:g}")
    elif schema is bool:
        if not isinstance(data, bool):
            fail(f"expected true or false, got {brief(data)}")
    elif schema is str:
        if not isinstance(data, str):
            fail(f"expected a string, got {brief(data)}")
        if not data.isprintable() or len(data) > 4096:
            fail(f"expected one printable line of at most 4096 characters, got {brief(data)}")
        if pattern in CHOICES and data not in CHOICES[pattern]:
            fail(f"must be one of {', '.join(repr(c) for c in CHOICES[pattern])}, got {brief(data)}")
    elif origin is list:
        if not isinstance(data, list):
            fail(f"expected a list, got {brief(data)}")
        if len(data) > MAX_ENTRIES.get(pattern, 10_000):
            fail(f"{len(data)} entries, more than the limit of {MAX_ENTRIES.get(pattern, 10_000)}")
        (item,) = typing.get_args(schema)
        for k, v in enumerate(data):
            check_data(v, item, source, join(where, k), pattern + "[]")
    elif origin is dict:
        if not isinstance(data, dict):
            fail(f"expected a mapping, got {brief(data)}")
        if len(data) > MAX_ENTRIES.get(pattern, 10_000):
            fail(f"{len(data)} entries, more than the limit of {MAX_ENTRIES.get(pattern, 10_000)}")
        _, item = typing.get_args(schema)
        for k, v in data.items():
            if not isinstance(k, str) or not k.isprintable() or not k:
                fail(f"expected names as keys, got {brief(k)}")
            check_data(v, item, source, join(where, k), f"{pattern}.*" if pattern else "*")
    else:  # a dataclass or MultibodyPlantConfig
        fields = dict(_fields(schema))
        if not isinstance(data, dict):
            fail(f"expected a mapping of {getattr(schema, '__name__', 'scenario')} fields, got {brief(data)}")
        for k, v in data.items():
            if k not in fields:
                key = join(where, k) if isinstance(k, str) else where or "(top level)"
                raise ScenarioError(f"{source}: {key}: unknown field (one of {', '.join(fields)})")
            check_data(v, fields[k], source, join(where, k), join(pattern, k))


def scenario_data(sc: Scenario) -> dict:
    """A Scenario as plain data (the YAML it would be written as)."""
    import dataclasses

    def plain(x):
        if dataclasses.is_dataclass(x):
            return {f.name: plain(getattr(x, f.name)) for f in dataclasses.fields(x)}
        if isinstance(x, MultibodyPlantConfig):
            return {f.name: getattr(x, f.name) for f in MultibodyPlantConfig.__fields__}
        if isinstance(x, list):
            return [plain(v) for v in x]
        if isinstance(x, dict):
            return {k: plain(v) for k, v in x.items()}
        return x

    return plain(sc)


def load_scenario(path: str | Path | None = None, contact_model: str | None = None, schema: type = Scenario) -> Scenario:
    """Load a scenario YAML (the Fig. 6 run when path is None); `schema()`
    (Scenario or a dataclass extending it) fills what the file leaves out. The file is read by the safe loader
    (`rolldrake.inputs`) and its fields checked (`check_data`) before
    `yaml_load_typed` builds the dataclasses from the checked data."""
    import yaml

    from ..inputs import load_yaml, shown

    path = Path(path) if path is not None else DEFAULT_SCENARIO
    source = shown(path)
    data, _ = load_yaml(path, ScenarioError, kind="scenario")
    check_data(data, schema, source)
    # floats written as floats (an integer 1000 for a float field is fine in the file)
    text = yaml.safe_dump(_floats(data, schema))
    try:
        sc = yaml_load_typed(schema=schema, data=text, defaults=schema())
    except Exception as e:  # pydrake's yaml raises several kinds; each becomes one line
        from ..inputs import clip

        raise ScenarioError(f"{source}: (top level): {clip(str(e) or type(e).__name__, 120)}") from None
    sc.source = source
    if contact_model is not None:
        sc.plant.contact_model = contact_model
    validate(sc)
    return sc


def _floats(data, schema):
    """The checked data with integers where the schema has floats made floats."""
    import typing

    schema, optional = _optional(schema)
    if optional and data is None:
        return None
    origin = typing.get_origin(schema)
    if schema is float:
        return float(data)
    if origin is list:
        return [_floats(v, typing.get_args(schema)[0]) for v in data]
    if origin is dict:
        return {k: _floats(v, typing.get_args(schema)[1]) for k, v in data.items()}
    if isinstance(data, dict) and schema not in (str, bool, int):
        fields = dict(_fields(schema))
        return {k: _floats(v, fields[k]) for k, v in data.items()}
    return data


def validate(sc: Scenario) -> None:
    """Field checks that need no grasp (names of zeta components are checked
    against the grasp when the run is built)."""

    def fail(field_name, problem):
        raise ScenarioError(f"{sc.source}: {field_name}: {problem}")

    check_data(scenario_data(sc), type(sc), sc.source)

    def finite(name, x):
        if not math.isfinite(x):
            fail(name, f"must be finite, got {x}")

    for name, kind in (("moves", list), ("initial_error", dict), ("gains", dict), ("gravity", list)):
        if not isinstance(getattr(sc, name), kind):
            fail(name, f"expected a {'list' if kind is list else 'mapping'}, got {getattr(sc, name)!r}")
    for k, mv in enumerate(sc.moves):
        finite(f"moves[{k}].delta", mv.delta)
        if not (math.isfinite(mv.start) and math.isfinite(mv.end) and 0 <= mv.start < mv.end):
            fail(f"moves[{k}]", f"needs 0 <= start < end, got start {mv.start}, end {mv.end}")
    for name, x in sc.initial_error.items():
        finite(f"initial_error.{name}", x)
    gains = [("kp", sc.kp), ("kv", sc.kv)] + [(f"gains.{n}.{k}", getattr(g, k)) for n, g in sc.gains.items() for k in ("kp", "kv")]
    for name, x in gains:
        if not (math.isfinite(x) and x >= 0):
            fail(name, f"gains must be finite and non-negative, got {x}")
    for name in ("duration", "log_period", "slip_threshold", "divergence_error", "settle_time"):
        x = getattr(sc, name)
        if not (math.isfinite(x) and x > 0):
            fail(name, f"must be positive, got {x}")
    if len(sc.gravity) != 3 or not all(math.isfinite(g) for g in sc.gravity):
        fail("gravity", f"expected 3 finite components, got {sc.gravity}")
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
    if not (math.isfinite(f.tangential_weight) and f.tangential_weight >= 0):
        fail("internal_force.tangential_weight", f"must be finite and non-negative, got {f.tangential_weight}")
    if not (f.min_normal is None or f.min_normal >= 0) or not f.period > 0:
        fail("internal_force", "min_normal must be >= 0 and period > 0")
    if sc.control_period > 0:
        k = f.period / sc.control_period
        if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
            fail("internal_force.period", f"must be a multiple of control_period ({sc.control_period}), got {f.period}")
        k = sc.log_period / sc.control_period
        if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
            fail("log_period", f"must be a multiple of control_period ({sc.control_period}), got {sc.log_period}")
    for name in ("kp", "kv"):
        x = getattr(sc.self_motion, name)
        if not (math.isfinite(x) and x >= 0):
            fail(f"self_motion.{name}", f"must be finite and non-negative, got {x}")
    g = sc.generated_hand
    if g.joints < 2:
        fail("generated_hand.joints", f"a planar finger needs at least two joints (Section IX), got {g.joints}")
    for name in ("link_mass", "link_ratio", "pad_ratio", "clearance"):
        x = getattr(g, name)
        if not (math.isfinite(x) and x > 0):
            fail(f"generated_hand.{name}", f"must be positive, got {x}")
    if not g.bends or not all(math.isfinite(b) and 0 < b < 180 for b in g.bends):
        fail("generated_hand.bends", f"expected a list of total bends in (0, 180) deg, got {g.bends}")
    c = sc.contact
    for name in ("point_stiffness", "hunt_crossley_dissipation", "hydroelastic_modulus", "mesh_resolution"):
        x = getattr(c, name)
        if not (math.isfinite(x) and x > 0):
            fail(f"contact.{name}", f"must be positive, got {x}")


def check_zeta_names(sc: Scenario, zeta: tuple[str, ...]) -> None:
    """Every name in moves, initial_error and gains is a zeta component."""
    valid = ", ".join(zeta)
    named = [(f"moves[{k}].zeta", mv.zeta) for k, mv in enumerate(sc.moves)]
    named += [(f"initial_error.{n}", n) for n in sc.initial_error] + [(f"gains.{n}", n) for n in sc.gains]
    for where, name in named:
        if name not in zeta:
            raise ScenarioError(f"{sc.source}: {where}: unknown zeta component {name!r} (valid: {valid})")


def gains_of(sc: Scenario, zeta: tuple[str, ...]) -> tuple[list[float], list[float]]:
    """K_P, K_V diagonals in zeta order."""
    kp = [sc.gains[z].kp if z in sc.gains else sc.kp for z in zeta]
    kv = [sc.gains[z].kv if z in sc.gains else sc.kv for z in zeta]
    return kp, kv
