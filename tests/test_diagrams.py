"""Block diagrams: each run's systems and connections against the committed
structure (diagrams/<run>.json) and drawing (diagrams/<run>.svg), the compact
drawing of any Diagram, and the committed SVGs' legibility in headless Chromium."""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import sys

import pytest
from conftest import ROOT

from rolldrake.simulation.diagrams import RUNS, run_diagram
from rolldrake.simulation.outputs import block_diagram
from rolldrake.simulation.outputs.block_diagram import compact_dot, layout, structure, svg_edges, svg_page

DIAGRAMS = ROOT / "diagrams"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# headless, and no background connections (the machine has no network but loopback)
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"]
CHROMIUM_FLAGS += ["--disable-component-update", "--disable-sync"]


def connection_set(d: dict) -> set[tuple]:
    return {tuple(c) for c in d["connections"]}


def wiring_diff(code: dict, committed: dict) -> str:
    """What the code's diagram has that the committed one lacks, and back."""
    added, removed = connection_set(code) - connection_set(committed), connection_set(committed) - connection_set(code)
    sys_added = set(code["systems"].items()) - set(committed["systems"].items())
    sys_removed = set(committed["systems"].items()) - set(code["systems"].items())
    return (
        f"connections added {sorted(added)}, removed {sorted(removed)}; "
        f"systems added {sorted(sys_added)}, removed {sorted(sys_removed)}"
    )


@pytest.fixture(scope="module")
def built():
    """run -> the Structure of the diagram its builder makes now."""
    return {run: structure(run_diagram(run)) for run in RUNS}


@pytest.mark.parametrize("run", sorted(RUNS))
def test_run_wiring_matches_committed_structure(built, run):
    """The systems and connections of the run's diagram are the committed ones
    (a connection added or removed, a system renamed or replaced fails this)."""
    code = built[run].to_dict()
    committed = json.loads((DIAGRAMS / f"{run}.json").read_text(encoding="utf-8"))
    assert code == committed, (
        f"{wiring_diff(code, committed)}: run `rolldrake diagram --run {run}` and commit diagrams/"
    )


@pytest.mark.parametrize("run", sorted(RUNS))
def test_committed_svg_draws_that_structure(built, run):
    """The committed SVG draws exactly the diagram's connections (edge ids
    name tail and head ports) and a box per system, whatever Graphviz's layout."""
    st = built[run]
    svg = (DIAGRAMS / f"{run}.svg").read_text(encoding="utf-8")
    assert svg_edges(svg) == layout(st).edges(st), f"diagrams/{run}.svg is stale: run `rolldrake diagram --run {run}`"
    other = compact_dot(st).replace("rankdir=TB; ranksep=0.3; nodesep=0.3;", "rankdir=LR; ranksep=1.0; nodesep=0.8;")
    relaid = subprocess.run(["dot", "-Tsvg"], input=other, capture_output=True, text=True, check=True).stdout
    assert relaid != svg and svg_edges(relaid) == svg_edges(svg)  # another layout: the same wiring
    titles = {html.unescape(t) for t in re.findall(r'<g id="node\d+" class="node">\s*<title>(.*?)</title>', svg)}
    lay = layout(st)
    boxes = {n for n, _ in lay.inputs.values()} | {n for n, _ in lay.outputs.values()} | set(lay.junctions.values())
    assert titles == boxes


def test_compact_track_diagram_shows_connected_ports_only(built):
    """The plant is drawn as an outputs box and an inputs box holding just its
    connected ports; its ~60 unconnected ones are absent; the loop through the
    plant (state -> ζ estimator -> eq. 25 controller -> actuation) is bold."""
    st = built["track"]
    dot = compact_dot(st)
    cells = dict(re.findall(r'^  "([^"]+)" \[label=<(.*)>\];$', dot, re.M))
    ports = lambda node: set(re.findall(r'PORT="[uy]\d+"[^>]*>[▾▸] ([^<]+)<', cells[node]))  # noqa: E731
    assert ports("plant (outputs)") == {"geometry_pose", "deformable_body_configuration", "state", "contact_results"}
    assert ports("plant (inputs)") == {"geometry_query", "actuation"}
    assert "plant" not in cells
    for unconnected in (
        "WorldModelInstance_actuation",
        "body_poses",
        "f2_generalized_contact_forces",
        "reaction_forces",
    ):
        assert unconnected not in dot
    assert block_diagram.loop_systems(st) == {"plant", "ζ estimator", "eq. 25 controller"}
    for name in ("ζ estimator", "eq. 25 controller", "contact monitor", "run checks", "ζ_d trajectory"):
        assert name in cells
    assert "internal-force QP" in cells["eq. 25 controller"] and "(eq. 25)" in cells["eq. 25 controller"]
    labels = {html.unescape(t).strip("\xa0") for t in re.findall(r"label=<([^<>]+)>", dot)}
    assert {"ζ (4)", "τ (8)", "x = (q, v) (28)", "ζ_d, ζ̇_d, ζ̈_d (12)", "D_LB, D_O, B", "f_int = N_B k_B (8)"} <= labels


def test_any_diagram_is_drawn_from_its_connections():
    """A Diagram of Drake primitives: two sources into an adder, the sum to a
    logger, an unconnected extra input; boxes, edges and labels follow the wiring."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput

    b = DiagramBuilder()
    a = b.AddNamedSystem("a", ConstantVectorSource([1.0, 2.0]))
    c = b.AddNamedSystem("c", ConstantVectorSource([3.0, 4.0]))
    add = b.AddNamedSystem("sum", Adder(3, 2))
    b.Connect(a.get_output_port(), add.get_input_port(0))
    b.Connect(c.get_output_port(), add.get_input_port(2))
    LogVectorOutput(add.get_output_port(), b).set_name("log sum")
    b.ExportInput(add.get_input_port(1))
    st = structure(b.Build())
    assert st.to_dict()["connections"] == [
        ["a", "y0", "sum", "u0", 2],
        ["c", "y0", "sum", "u2", 2],
        ["sum", "sum", "log sum", "data", 2],
    ]
    dot = compact_dot(st)
    assert 'PORT="u1"' not in dot and 'PORT="u0"' in dot and 'PORT="u2"' in dot  # the unconnected input is not drawn
    assert {html.unescape(t).strip("\xa0") for t in re.findall(r"label=<([^<>]+)>", dot)} >= {"y0 (2)", "sum (2)"}
    assert "branch" not in dot and block_diagram.loop_systems(st) == set()
    svg = subprocess.run(["dot", "-Tsvg"], input=dot, capture_output=True, text=True, check=True).stdout
    assert svg_edges(svg) == {("a:y0", "sum:u0"), ("c:y0", "sum:u2"), ("sum:y0", "log sum:u0")}


def test_structure_test_sees_a_connection_added_or_removed(monkeypatch):
    """Wire the track run differently (one more logged signal; the contact
    monitor without its geometry input): the comparison with the committed
    structure names exactly that connection."""
    from rolldrake.simulation.runs import builders, tracking

    committed = json.loads((DIAGRAMS / "track.json").read_text(encoding="utf-8"))
    real_loggers = tracking.add_loggers

    def more_loggers(builder, ports, period):
        est = builder.GetSubsystemByName("ζ estimator")
        return real_loggers(builder, {**ports, "zeta_dot": est.zeta_dot_output}, period)

    monkeypatch.setattr(tracking, "add_loggers", more_loggers)
    code = structure(run_diagram("track")).to_dict()
    assert connection_set(code) - connection_set(committed) == {
        ("ζ estimator", "zeta_dot", "logger zeta_dot", "data", 4)
    }
    assert connection_set(committed) <= connection_set(code)
    monkeypatch.setattr(tracking, "add_loggers", real_loggers)

    def monitor_without_geometry(builder, plant, scene_graph, hand, grasp, estimator):
        mon = builder.AddNamedSystem("contact monitor", builders.ContactMonitor(plant, scene_graph, hand, grasp))
        builder.Connect(plant.get_contact_results_output_port(), mon.contact_results_input)
        return mon

    monkeypatch.setattr(tracking, "add_contact_monitor", monitor_without_geometry)
    code = structure(run_diagram("track")).to_dict()
    assert connection_set(committed) - connection_set(code) == {
        ("ζ estimator", "geometry", "contact monitor", "geometry", None)
    }
    assert connection_set(code) <= connection_set(committed)


def test_diagram_command_writes_the_compact_diagram(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "diagram", "--out", str(tmp_path)], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert json.loads((tmp_path / "track.json").read_text(encoding="utf-8")) == json.loads(
        (DIAGRAMS / "track.json").read_text(encoding="utf-8")
    )
    assert svg_edges((tmp_path / "track.svg").read_text(encoding="utf-8")) == svg_edges(
        (DIAGRAMS / "track.svg").read_text(encoding="utf-8")
    )
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "diagram", "--full", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr
    full = (tmp_path / "track_full.dot").read_text(encoding="utf-8")
    assert "WorldModelInstance_actuation" in full and "ζ estimator" in full  # every port, Drake's drawing
    assert "<svg" in (tmp_path / "track_full.svg").read_text(encoding="utf-8")


def test_diagram_for_any_grasp(tmp_path, built):
    """chain3 (three discs, six fingers, generated hand): the same systems and
    wiring as Fig. 6, with the grasp's sizes (ζ: 5, τ: 12 actuators)."""
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rolldrake",
            "diagram",
            "--grasp",
            str(ROOT / "models/grasps/chain3.yaml"),
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr
    chain = json.loads((tmp_path / "track.json").read_text(encoding="utf-8"))
    fig6 = built["track"].to_dict()
    assert chain["systems"] == fig6["systems"]
    assert {tuple(c[:4]) for c in chain["connections"]} == {tuple(c[:4]) for c in fig6["connections"]}
    size = {(c[0], c[1]): c[4] for c in chain["connections"]}
    assert (
        size["ζ estimator", "zeta"] == 5
        and size["eq. 25 controller", "tau"] == 12
        and size["ζ_d trajectory", "y0"] == 15
    )


@pytest.mark.parametrize(
    "argv,message",
    [
        (
            ["--run", "experiment", "--grasp", "models/grasps/fig9.yaml"],
            "error: --grasp: the experiment run takes its grasp",
        ),
        (["--run", "nope"], "error: --run nope: unknown run (valid: track, experiment, lift, validate)"),
        (["--scenario", "nope.yaml"], "error: nope.yaml"),
    ],
)
def test_diagram_bad_input_one_line(tmp_path, argv, message):
    out = subprocess.run(
        [sys.executable, "-m", "rolldrake", "diagram", *argv, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    lines = [ln for ln in out.stderr.strip().splitlines() if not ln.startswith("INFO:drake")]
    assert out.returncode == 2 and len(lines) == 1 and lines[0].startswith(message), out.stderr
    assert not list(tmp_path.iterdir())


def measure_in_chromium(svg_file, tmp_path, width=1600):
    """Render the SVG at its own size in a `width` px wide window; the page's
    script measures the SVG and every <text> label (svg_page)."""
    page = tmp_path / "page.html"
    page.write_text(svg_page(svg_file.read_text(encoding="utf-8"), width), encoding="utf-8")
    out = subprocess.run(
        [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}"]
        + [f"--window-size={width},1000", "--virtual-time-budget=2000", "--dump-dom", page.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    m = re.search(r'<pre id="measure">(.*?)</pre>', out.stdout, re.S)
    assert m and m.group(1), out.stderr[-2000:]
    return json.loads(html.unescape(m.group(1)))


@pytest.mark.parametrize("run", sorted(RUNS))
def test_committed_svg_fits_1600_px_and_is_legible(tmp_path, run):
    """In a 1600 px wide Chromium window, at its own size, the diagram fits
    the width and every label is at least 10 px tall."""
    assert CHROMIUM, "chromium is installed by scripts/setup"
    m = measure_in_chromium(DIAGRAMS / f"{run}.svg", tmp_path)
    assert m["viewport"] == 1600
    assert 0 < m["width"] <= 1600, m["width"]
    texts = [t for t in m["texts"] if t["text"].strip()]
    assert len(texts) >= 20
    small = [(t["text"], round(t["height"], 1)) for t in texts if t["height"] < 10.0]
    assert not small, f"labels under 10 px: {small}"
    outside = [t["text"] for t in texts if t["left"] < 0 or t["right"] > 1600]
    assert not outside, f"labels outside the window: {outside}"
