"""Condition maps: the batched analysis against `analyze`, cell by cell; specs."""

import copy

import numpy as np
import pytest
import yaml
from conftest import GRASPS, ROOT, random_grasp_dict

from rolldrake.analysis.batch import (
    analyze_batch,
    batch_from_grasps,
    batch_rows,
    friction_margin_bisection,
    reference_row,
)
from rolldrake.analysis.grasp import GraspError, grasp_from_dict
from rolldrake.grids.maps import analyze_cells, load_map_spec, map_spec_from_dict
from rolldrake.grids.spec import SpecError

COLUMNS = ("I_M", "I_I", "I_IO", "condition_1", "condition_2", "condition_3", "margin", "error")


#: The margin's tolerance. Both analyze and the batch compute kappa* = 1 - margin exactly
#: (simplex.kappa_certified, to 1e-6) and agree to round-off; a cell whose exactness check
#: fails is bisected instead, from above: by analyze (forces.friction_margin_bisection) to
#: 16**-3 = 1/4096, by the batch (simplex.FRAC_STEPS) to 2**-14. Hence batch - analyze lies
#: in [-2**-14, 1/4096] (plus round-off), not symmetrically.
MARGIN_BELOW, MARGIN_ABOVE = 2.0**-14 + 2e-6, 16.0**-3 + 2e-6


def assert_rows_equal(got, want, where):
    for k in COLUMNS:
        if k == "margin" and got[k] is not None and want[k] is not None:
            assert -MARGIN_BELOW <= got[k] - want[k] <= MARGIN_ABOVE, (where, k, got, want)
        else:
            assert got[k] == want[k], (where, k, got, want)


def perturbed(rng, d, n):
    """n random cells of a grasp: friction, every finger angle, masses."""
    out = []
    for _ in range(n):
        e = copy.deepcopy(d)
        e["friction"] = float(rng.uniform(0.02, 1.2))
        for f in e["finger_contacts"]:
            f["angle_deg"] = float(rng.uniform(0, 360)) if rng.random() < 0.6 else f["angle_deg"]
        for o in e["objects"]:
            o["mass"] = float(rng.uniform(0.2, 3.0))
        out.append(e)
    return out


@pytest.mark.parametrize("name", ["fig3a", "fig3b", "fig3c", "fig3d", "fig9", "chain3", "disc3"])
def test_batch_agrees_with_analyze_on_random_cells(rng, name):
    cells = perturbed(rng, yaml.safe_load((GRASPS / f"{name}.yaml").read_text()), 40)
    grasps = [grasp_from_dict(d, name) for d in cells]
    res = analyze_batch(batch_from_grasps(grasps))
    assert not res.fallback.any()
    for k, (row, g) in enumerate(zip(batch_rows(res), grasps)):
        assert_rows_equal(row, reference_row(g), (name, k))


def test_random_shapes_agree(rng):
    """Random trees of 1-3 discs with 1-3 fingers each: several cells of each shape."""
    seen = set()
    for trial in range(12):
        d = random_grasp_dict(rng, 2, int(rng.integers(1, 4)))
        cells = perturbed(rng, d, 6)
        grasps = []
        for c in cells:
            try:
                grasps.append(grasp_from_dict(c))
            except GraspError:
                pass
        if not grasps:
            continue
        res = analyze_batch(batch_from_grasps(grasps))
        for k, (row, g) in enumerate(zip(batch_rows(res), grasps)):
            if row is not None:
                assert_rows_equal(row, reference_row(g), (trial, k))
                seen.add((row["condition_1"], row["condition_2"], row["condition_3"]))
    assert (True, True, True) in seen and (True, True, False) in seen


def test_table_1_through_the_batch():
    """The four Table I rows (hand-checked against the paper) from the batch."""
    want = {
        "a": (4, 0, 0, True, True, False),
        "b": (4, 1, 0, False, True, False),
        "c": (4, 4, 0, True, True, True),
        "d": (3, 6, 1, True, False, None),
    }
    for c, w in want.items():
        g = grasp_from_dict(yaml.safe_load((GRASPS / f"fig3{c}.yaml").read_text()), c)
        row = batch_rows(analyze_batch(batch_from_grasps([g])))[0]
        assert tuple(row[k] for k in COLUMNS[:6]) == w
    # Fig. 3(c)'s fingers push through the disc centres: a squeeze without friction holds it
    g = grasp_from_dict(yaml.safe_load((GRASPS / "fig3c.yaml").read_text()))
    assert batch_rows(analyze_batch(batch_from_grasps([g])))[0]["margin"] == 1.0


@pytest.mark.parametrize("mu", [0.3, 0.5, 1.0, 2.0])
def test_margin_of_a_two_finger_squeeze_by_hand_through_the_batch(mu):
    """One disc squeezed along a chord at beta = 20 deg from both contact normals
    (test_condition3._two_finger_disc): margin = 1 - tan(beta) / mu, 0 where
    tan(beta) > mu (Condition 3 fails), to the bisection's resolution (2**-14)."""
    from test_condition3 import _two_finger_disc

    g = grasp_from_dict(_two_finger_disc(20.0, mu))
    row = batch_rows(analyze_batch(batch_from_grasps([g])))[0]
    want = max(0.0, 1 - np.tan(np.radians(20.0)) / mu)
    assert row["condition_3"] is bool(want > 0)
    assert row["margin"] == pytest.approx(want, abs=2.0**-14)


def test_cells_with_invalid_grasps_and_every_fast_path(rng):
    """analyze_cells (the map's chunk) against grasp_from_dict + analyze for
    cells moving positions and radii (some overlap or stop touching), masses,
    frictions and angles."""
    base = yaml.safe_load((GRASPS / "fig3c.yaml").read_text())
    paths = [
        "objects[1].position[0]",
        "objects[0].radius",
        "objects[1].mass",
        "object_friction",
        "finger_contacts[2].friction",
        "finger_contacts[0].angle_deg",
    ]
    k = 60
    values = np.column_stack(
        [
            rng.choice([0.1, 0.1, 0.1, 0.09, 0.12, 0.1001], k),
            rng.choice([0.1, 0.1, 0.1, 0.08], k),
            rng.uniform(0.2, 3, k),
            rng.uniform(0.05, 1.0, k),
            rng.uniform(0.05, 0.9, k),
            rng.uniform(150, 300, k),
        ]
    )
    rows = analyze_cells(base, paths, values, "fig3c.yaml")
    errors = 0
    from rolldrake.grids.spec import cell_dict, parse_path

    for c in range(k):
        d = cell_dict(base, [parse_path(p) for p in paths], values[c])
        try:
            want = reference_row(grasp_from_dict(d, "fig3c.yaml"))
        except GraspError as e:
            want = {**{key: None for key in COLUMNS}, "error": str(e).removeprefix("fig3c.yaml: ")}
            errors += 1
        assert_rows_equal(rows[c], want, c)
    assert 0 < errors < k


def write_spec(tmp_path, data):
    p = tmp_path / "spec.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


BAD = [
    (
        "unknown path",
        {"finger_contacts[9].angle_deg": {"from": 0, "to": 1, "steps": 2}},
        "vary.finger_contacts[9].angle_deg: unknown path",
    ),
    ("not a number", {"objects[0].name": {"from": 0, "to": 1, "steps": 2}}, "vary.objects[0].name: is not a number"),
    ("empty range", {"friction": {"from": 0.1, "to": 1, "steps": 0}}, "vary.friction.steps: empty range"),
    ("empty values", {"friction": {"values": []}}, "vary.friction.values: empty range"),
    ("from equals to", {"friction": {"from": 0.5, "to": 0.5, "steps": 3}}, "vary.friction: empty range"),
    (
        "too many",
        {p: {"values": [0.5]} for p in ("friction", "object_friction", "objects[0].mass", "objects[1].mass")},
        "vary: 4 parameters",
    ),
    (
        "too many steps",
        {"friction": {"from": 0.1, "to": 1, "steps": 100_000_000}},
        "vary.friction.steps: 100000000 steps, more than the limit",
    ),
    (
        "too many cells",
        {
            "friction": {"from": 0.1, "to": 1, "steps": 10_000},
            "finger_contacts[0].angle_deg": {"from": 180, "to": 270, "steps": 10_000},
        },
        "vary: 100000000 cells, more than the limit",
    ),
    ("no parameter", {}, "vary: expected a mapping of 1 to 3 paths"),
]


@pytest.mark.parametrize("label,vary,message", BAD, ids=[b[0] for b in BAD])
def test_bad_map_specs_exit_2_with_one_line(tmp_path, capsys, label, vary, message):
    from rolldrake.cli import main

    spec = write_spec(tmp_path, {"grasp": str(GRASPS / "fig3c.yaml"), "vary": vary})
    assert main(["map", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {spec}: {message}"), err
    assert not (tmp_path / "out").exists()


def test_shipped_map_specs_load():
    for p in sorted((ROOT / "models" / "maps").glob("*.yaml")):
        spec = load_map_spec(p)
        assert 1 <= len(spec.axes) <= 3 and spec.size > 100


def test_linked_path_moves_both_fingers():
    link = [{"path": "finger_contacts[1].angle_deg", "scale": -1, "offset": 180}]
    spec = map_spec_from_dict(
        {
            "grasp": str(GRASPS / "fig3a.yaml"),
            "vary": {"finger_contacts[0].angle_deg": {"values": [200.0, 225.0], "link": link}},
        }
    )
    assert spec.set_paths() == ["finger_contacts[0].angle_deg", "finger_contacts[1].angle_deg"]
    assert spec.set_values().tolist() == [[200.0, -20.0], [225.0, -45.0]]
    with pytest.raises(SpecError, match="link"):
        map_spec_from_dict(
            {"grasp": str(GRASPS / "fig3a.yaml"), "vary": {"friction": {"values": [1.0], "link": [{"path": "nope"}]}}}
        )


def test_base_files_go_through_the_safe_loader(tmp_path, capsys):
    """A map's grasp and a sweep's scenario are read like any input file: a
    FIFO or an alias bomb is refused in one line naming the spec and field."""
    import os

    from rolldrake.cli import main

    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(
        "".join(
            f"{c}: &{c} [{', '.join(['*' + p] * 9) if p else '1'}]\n" for p, c in zip([None, *"abcdefg"], "abcdefgh")
        )
    )
    for kind, field, base, problem in (
        ("map", "grasp", fifo, "(file): is a FIFO, not a regular file"),
        ("map", "grasp", bomb, "h: the YAML expands to more than"),
        ("sweep", "scenario", fifo, "(file): is a FIFO, not a regular file"),
        ("sweep", "scenario", bomb, "h: the YAML expands to more than"),
    ):
        spec = write_spec(
            tmp_path, {field: str(base), "vary": {"friction" if kind == "map" else "kp": {"values": [1.0]}}}
        )
        assert main([kind, str(spec), "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith(f"error: {spec}: {field}: {base}: {problem}"), err


@pytest.mark.parametrize(
    "grasp,paths,value,message",
    [
        ("fig3c.yaml", ["friction"], 100.0, "friction: must be at most 10, got 100"),
        ("fig3c.yaml", ["finger_contacts[2].friction"], 11.0, "finger_contacts[2].friction: must be at most 10"),
        ("fig3c.yaml", ["objects[0].mass"], 1.0e30, "objects[0].mass: must be at most 1e+06"),
        ("fig3c.yaml", ["objects[1].mass"], 1.0e5, "more than 10000 times that of"),  # the mass ratio
        ("fig3c.yaml", ["objects[0].position[1]"], 2.0e4, "objects[0].position"),
        ("fig3a.yaml", ["finger_contacts[1].angle_deg"], 880.0, "must be within +-720, got 880"),
    ],
)
def test_the_fast_path_refuses_what_the_limits_table_refuses(grasp, paths, value, message):
    """A map cell outside the grasp file's limits (inputs.limits, the GRASP_* section) is invalid
    with the table's words, as `analyze` says of the same file: the batch's own fast path does not
    let it through (friction 100, a 1e30 kg disc and an 880 deg finger once came out valid)."""
    base = yaml.safe_load((GRASPS / grasp).read_text())
    rows = analyze_cells(base, paths, np.array([[value]]), grasp)
    assert message in rows[0]["error"], rows[0]
    assert rows[0]["condition_3"] is None


def test_exact_batch_margin_equals_its_bisection(rng):
    """The batch's exact kappa* (simplex.kappa_cells) against its bisection
    (batch.friction_margin_bisection, 2**-14 from above) on perturbed Table I (c), chain and disc cells."""
    for name in ("fig3c", "chain3", "disc3"):
        grasps = []
        for c in perturbed(rng, yaml.safe_load((GRASPS / f"{name}.yaml").read_text()), 60):
            try:
                grasps.append(grasp_from_dict(c, name))
            except GraspError:
                pass
        b = batch_from_grasps(grasps)
        exact, bisect = analyze_batch(b), analyze_batch(b, margin=friction_margin_bisection)
        both = np.isfinite(exact.margin) & np.isfinite(bisect.margin)
        d = exact.margin[both] - bisect.margin[both]  # margin = 1 - kappa: the bisection's kappa is from above
        assert np.all(d >= -2e-6) and np.all(d <= 2.0**-14 + 2e-6), (name, d.min(), d.max())
        assert np.count_nonzero((exact.margin > 0) & (exact.margin < 1)) >= 5, name


def test_small_maps_run_in_process_with_the_same_rows():
    """A map of at most IN_PROCESS_CELLS cells and no cluster asked for runs in the calling
    process (Dask's synchronous scheduler): no workers are started, and its rows are
    those of the cells analysed directly; asking for workers, a scheduler or a client
    keeps the cluster."""
    from rolldrake.grids.maps import IN_PROCESS_CELLS, run_map, scheduler_for

    assert scheduler_for(IN_PROCESS_CELLS) == "synchronous"
    assert scheduler_for(IN_PROCESS_CELLS + 1) == "distributed"
    assert scheduler_for(10, workers=2) == scheduler_for(10, scheduler="tcp://x:1") == "distributed"
    spec = map_spec_from_dict(
        {
            "grasp": str(GRASPS / "fig3c.yaml"),
            "vary": {
                "friction": {"from": 0.1, "to": 1.0, "steps": 4},
                "finger_contacts[0].angle_deg": {"values": [200, 225, 250]},
            },
        }
    )
    run = run_map(spec, progress=False)
    assert run.workers == 1 and not run.interrupted and len(run.table) == 12
    want = analyze_cells(spec.base, spec.set_paths(), spec.set_values(), spec.grasp)
    for k, row in enumerate(want):
        for c in COLUMNS:
            got = run.table[c].iloc[k]
            assert (
                (row[c] is None and got is __import__("pandas").NA)
                or got == row[c]
                or (
                    isinstance(row[c], float) and abs(got - row[c]) < 1e-12  # the CSV table's float of the same value
                )
            ), (k, c, got, row[c])
