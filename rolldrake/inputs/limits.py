"""The limits of the input files' values: the only place a range is written.
The scenario files' (and the map and sweep specs' grids): `check_data`
(`rolldrake.inputs.typed`) enforces them, `check_flag` applies them to
command-line values, and the scenario file reference is generated from them
(`describe`, `table`). The grasp files' (the GRASP_* section at the end):
`rolldrake.analysis.grasp` enforces them with its own reader and words, and
the grasp file reference is generated from them (`grasp_table`).

Keys are path patterns inside a scenario file: "a.b" a nested field, "*" any
mapping key (`gains.*.kp`), "[]" any list entry (`moves[].delta`). All the
scenario schemas share them (Scenario, ExperimentScenario, LiftScenario), as
their fields of one name mean one thing.
"""

from __future__ import annotations

MAX_DURATION = 1.0e5  # s
MAX_TIME_STEP = 0.01  # s: coarser plant steps cannot resolve the contacts of these light fingers

#: path pattern -> (lo, hi, lo excluded[, hi excluded]); a number without an entry is within +-DEFAULT_BOUND
RANGES: dict[str, tuple] = {
    # ---- the tracking scenario (Scenario, models/scenarios/fig6.yaml) and the experiment's (sec9.yaml)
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
    "generated_hand.joints": (2, 10, False),  # a planar finger needs at least two joints (Section IX)
    "generated_hand.link_mass": (0.0, 100.0, True),
    "generated_hand.clearance": (0.0, 10.0, True),
    "generated_hand.link_lengths[]": (0.0, 100.0, True),
    "generated_hand.stem_lengths[]": (0.0, 100.0, True),
    "generated_hand.approach_deg[]": (-90.0, 90.0, False),  # beyond 90 deg a link would point away from the pad
    "generated_hand.pad_margin": (0.0, 10.0, True),
    "generated_hand.min_sigma": (0.0, 1.0, False),
    "generated_hand.envelope_position": (0.0, 1.0, False),
    "generated_hand.envelope_angle": (0.0, 3.2, False),
    "camera.rate": (0.0, 1e4, True), "camera.noise_position": (0.0, 1.0, False),
    "camera.noise_angle": (0.0, 10.0, False), "camera.latency": (0.0, 10.0, False),
    "camera.seed": (0, 2**31 - 1, False), "camera.gain": (0.0, 1.0, True),
    "plant.time_step": (0.0, MAX_TIME_STEP, True),  # > 0: the runs need a discrete plant
    "plant.penetration_allowance": (0.0, 1.0, True),
    "plant.stiction_tolerance": (0.0, 1.0, True),
    "plant.sap_near_rigid_threshold": (0.0, 1.0, False),
    # ---- the experiment's own fields (ExperimentScenario, models/scenarios/sec9.yaml; cross-field rule in
    # experiment.validate_experiment)
    "servo.kp": (0.0, 1e7, True), "servo.kd": (0.0, 1e5, False),
    "eq28.k": (0.0, 1e4, False), "eq28.self_motion": (0.0, 1e4, False),
    "tolerance": (0.0, 10.0, True), "tolerance_angle": (0.0, 10.0, True),
    # ---- the lift scenario (LiftScenario, models/scenarios/lift.yaml; cross-field rules in lift_scenario.check_lift)
    "finger.link_lengths[]": (0.0, 10.0, True), "finger.bends_deg[]": (-180.0, 180.0, False),
    "finger.contact_offset": (0.0, 10.0, True), "finger.link_width": (0.0, 1.0, True),
    "finger.link_mass": (0.0, 100.0, True), "finger.torques[]": (-1e3, 1e3, False),
    "finger.damping": (0.0, 1e3, False), "finger.q_span_deg": (0.0, 180.0, True),
    "table.friction": (0.0, 10.0, True), "table.thickness": (0.0, 10.0, True), "table.half_width": (0.0, 100.0, True),
    "lift_threshold": (0.0, 100.0, True), "rest_speed": (0.0, 100.0, True), "rest_window": (0.0, MAX_DURATION, True),
    "divergence_distance": (0.0, 100.0, True), "velocity_check_time": (0.0, MAX_DURATION, True),
}  # fmt: skip
CHOICES: dict[str, tuple[str, ...]] = {
    "plant.contact_model": ("point", "hydroelastic", "hydroelastic_with_fallback"),
    "plant.discrete_contact_approximation": ("", "tamsi", "sap", "similar", "lagged"),
    "plant.contact_surface_representation": ("triangle", "polygon"),
    "internal_force.mode": ("qp", "none"),
    "sensing": ("state", "joints", "camera"),
}
#: the most entries of a list or mapping (DEFAULT_MAX_ENTRIES for any other)
MAX_ENTRIES: dict[str, int] = {
    "moves": 1000,
    "generated_hand.link_lengths": 10,
    "generated_hand.stem_lengths": 10,
    "generated_hand.approach_deg": 20,
    "gains": 1000,
    "initial_error": 1000,
    "gravity": 3,
    "finger.link_lengths": 20,
    "finger.bends_deg": 20,
    "finger.torques": 20,
}
#: the fewest entries of a list or mapping (none for any other)
MIN_ENTRIES: dict[str, int] = {
    "generated_hand.link_lengths": 1,
    "generated_hand.stem_lengths": 1,
    "generated_hand.approach_deg": 1,
    "gravity": 3,
}

# ---- map and sweep specs (rolldrake.grids.maps)
MAX_PARAMETERS = 3  # varied paths of one spec
MAX_CELLS = 10_000_000  # cells of one map or sweep (10 million maps run in about half an hour here)
#: the most memory a grid may take on the machine that starts it (its cells times their cost below); a
#: grid over it is refused before anything runs (docs/decisions/grid-guards.md)
MAX_GRID_BYTES = 2 << 30  # 2 GiB
MAP_CELL_BYTES = 700  # per map cell: the grid, the result columns, the table and its CSV (a 9.9 M-cell map: > 6 GB)
TASK_CELL_BYTES = 20_000  # per sweep or lift-sweep cell: one Dask future, its task and its result row
#: worker processes of a local cluster: at most this many per core, and as many as the memory holds
MAX_WORKERS_PER_CORE = 4
WORKER_BYTES = 512 << 20  # what one worker process takes at least (Python, numpy, pydrake imported)
#: a run logs at most this many samples per plant step (log_period >= plant.time_step / it; typed.check_whole)
LOG_SAMPLES_PER_STEP = 10
#: seconds to reach a --scheduler (connect and handshake) before it is called unreachable
SCHEDULER_TIMEOUT = 10.0

DEFAULT_BOUND = 1e12
DEFAULT_MAX_ENTRIES = 10_000
MAX_STRING = 4096  # characters of one string value

# ---- the grasp file (models/grasps/*.yaml), read by rolldrake.analysis.grasp.grasp_from_dict
# Limits where a value could only give nonsense (docs/decisions/input-limits.md).
GRASP_FRICTION_RANGE = (0.0, 10.0)  # mu in (0, 10]: friction, object_friction, finger_contacts[].friction
GRASP_RADIUS_RANGE = (1e-4, 100.0)  # m
GRASP_RADIUS_RATIO_LIMIT = 1e3  # largest / smallest radius
GRASP_MASS_RANGE = (1e-6, 1e6)  # kg
GRASP_MASS_RATIO_LIMIT = 1e4  # heaviest / lightest object
GRASP_POSITION_LIMIT = 1e4  # m, |component|
GRASP_ANGLE_LIMIT = 720.0  # deg, |angle_deg|
GRASP_DIRECTION_LIMIT = 1e6  # |component| of a 3-D direction
GRASP_PATCH_LIMIT = 1.0  # m, patch_radius in [0, 1]
GRASP_CONE_EDGES_RANGE = (3, 64)
GRASP_MAX_NAME = 64  # characters of an object's or finger's name
GRASP_SPEED_LIMIT = 1e4  # m/s or rad/s, |state.zeta_dot component| (docs/decisions/condition-3-at-speed.md)
#: At most this many objects and finger contacts (analyze's cost grows with them; bench/analysis.py).
GRASP_MAX_OBJECTS = 1000
GRASP_MAX_FINGERS = 4000


def range_of(pattern: str) -> tuple[float, float, bool, bool]:
    """(lo, hi, lo excluded, hi excluded) of the numbers at `pattern`."""
    lo, hi, lo_open, *rest = RANGES.get(pattern, (-DEFAULT_BOUND, DEFAULT_BOUND, False))
    return lo, hi, lo_open, bool(rest and rest[0])


def in_range(pattern: str, x: float) -> bool:
    lo, hi, lo_open, hi_open = range_of(pattern)
    return (lo < x if lo_open else lo <= x) and (x < hi if hi_open else x <= hi)


def describe(pattern: str, unit: str = "") -> str:
    """The range as messages and the reference say it: '> 0 and <= 100000'."""
    lo, hi, lo_open, hi_open = range_of(pattern)
    return f"{'>' if lo_open else '>='} {lo:g} and {'<' if hi_open else '<='} {hi:g}{unit}"


def table() -> list[tuple[str, str]]:
    """(path pattern, limit) of every limit, for the scenario file reference."""
    rows = [(p, describe(p)) for p in RANGES]
    rows += [(p, "one of " + ", ".join(repr(c) for c in cs)) for p, cs in CHOICES.items()]
    for p in dict.fromkeys([*MIN_ENTRIES, *MAX_ENTRIES]):
        lo, hi = MIN_ENTRIES.get(p, 0), MAX_ENTRIES.get(p, DEFAULT_MAX_ENTRIES)
        rows.append((p, f"{lo} entries" if lo == hi else f"{lo} to {hi} entries"))
    return rows


def grasp_table() -> list[tuple[str, str]]:
    """(field, limit) of every numeric limit of a grasp file, for the grasp file reference."""
    mu = f"> {GRASP_FRICTION_RANGE[0]:g} and <= {GRASP_FRICTION_RANGE[1]:g}"
    return [
        ("friction", mu),
        ("object_friction", mu),
        ("objects", f"1 to {GRASP_MAX_OBJECTS} entries"),
        ("objects[].name", f"an identifier of at most {GRASP_MAX_NAME} characters"),
        ("objects[].radius", f">= {GRASP_RADIUS_RANGE[0]:g} and <= {GRASP_RADIUS_RANGE[1]:g} m"),
        ("objects[].radius", f"largest / smallest <= {GRASP_RADIUS_RATIO_LIMIT:g}"),
        ("objects[].mass", f">= {GRASP_MASS_RANGE[0]:g} and <= {GRASP_MASS_RANGE[1]:g} kg"),
        ("objects[].mass", f"heaviest / lightest <= {GRASP_MASS_RATIO_LIMIT:g}"),
        ("objects[].position[]", f"within +-{GRASP_POSITION_LIMIT:g} m"),
        ("finger_contacts", f"at most {GRASP_MAX_FINGERS} entries"),
        ("finger_contacts[].finger", f"an identifier of at most {GRASP_MAX_NAME} characters"),
        ("finger_contacts[].angle_deg", f"within +-{GRASP_ANGLE_LIMIT:g} deg"),
        ("finger_contacts[].direction[]", f"within +-{GRASP_DIRECTION_LIMIT:g}, not all 0"),
        ("finger_contacts[].friction", mu),
        ("cone_edges", f"an integer from {GRASP_CONE_EDGES_RANGE[0]} to {GRASP_CONE_EDGES_RANGE[1]}"),
        ("patch_radius", f">= 0 and <= {GRASP_PATCH_LIMIT:g} m"),
        ("state.zeta_dot.*", f"within +-{GRASP_SPEED_LIMIT:g} m/s or rad/s; keys: coordinates of zeta"),
    ]
