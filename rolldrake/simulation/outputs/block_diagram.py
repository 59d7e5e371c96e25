"""Block diagrams of the runs, drawn from a Diagram's structure (the runs
themselves are named in `simulation.diagrams`).

- `structure(diagram)`: what the diagram is, as data: its systems (named with
  `set_name`, the paper's names) and its connections (output port -> input
  port, with the signal's size); `structure_json` is the committed form
  (diagrams/<run>.json) that the tests compare against.
- `compact_dot(st)`: a Graphviz drawing of any such structure: connected
  ports only, each MultibodyPlant split into an inputs box and an outputs box
  (so that the feedback loop reads left to right), systems with their paper
  name, type and equation (`diagram_note`), edges labelled with the signal's
  symbol and size (e.g. `ζ (4)`), the loop through the plant drawn bold.

Drake is needed only to take a diagram's structure; the rendering works on
the structure alone.
"""

from __future__ import annotations

import html
import json
import re
from dataclasses import dataclass, field
from urllib.parse import quote, unquote

# --- structure ----------------------------------------------------------------


@dataclass(frozen=True)
class System:
    name: str
    type: str
    note: str = ""  # the system's equation(s), from its `diagram_note`


@dataclass(frozen=True, order=True)
class Connection:
    src: str
    out: str  # output port name
    dst: str
    inp: str  # input port name
    size: int | None  # vector size; None for an abstract value
    out_index: int = field(default=0, compare=False)
    inp_index: int = field(default=0, compare=False)


@dataclass
class Structure:
    name: str
    systems: list[System]
    connections: list[Connection]

    def to_dict(self) -> dict:
        return {
            "diagram": self.name,
            "systems": {s.name: s.type for s in self.systems},
            "connections": [[c.src, c.out, c.dst, c.inp, c.size] for c in sorted(self.connections)],
        }


def short_type(system) -> str:
    """'drake::multibody::MultibodyPlant<double>' -> 'MultibodyPlant'."""
    t = re.sub(r"<.*>", "", system.GetSystemType())
    return re.split(r"::|\.", t)[-1]


def structure(diagram) -> Structure:
    """The systems and connections of a Diagram (one level deep)."""
    systems = [System(s.get_name(), short_type(s), getattr(s, "diagram_note", "")) for s in diagram.GetSystems()]
    names = [s.name for s in systems]
    if len(set(names)) != len(names):
        raise ValueError(f"diagram {diagram.get_name()}: system names are not unique: {names}")
    conns = []
    for (dst, i), (src, o) in diagram.connection_map().items():
        op, ip = src.get_output_port(o), dst.get_input_port(i)
        size = op.size() if op.get_data_type().name == "kVectorValued" else None
        conns.append(Connection(src.get_name(), op.get_name(), dst.get_name(), ip.get_name(), size, int(o), int(i)))
    return Structure(diagram.get_name(), systems, sorted(conns))


def structure_json(st: Structure) -> str:
    """The committed form: one system and one connection per line."""
    d = st.to_dict()
    lines = ["{", f'  "diagram": {json.dumps(d["diagram"], ensure_ascii=False)},', '  "systems": {']
    items = list(d["systems"].items())
    lines += [
        f"    {json.dumps(k, ensure_ascii=False)}: {json.dumps(v)}{',' if n < len(items) - 1 else ''}"
        for n, (k, v) in enumerate(items)
    ]
    lines += ["  },", '  "connections": [']
    cs = d["connections"]
    lines += [f"    {json.dumps(c, ensure_ascii=False)}{',' if n < len(cs) - 1 else ''}" for n, c in enumerate(cs)]
    lines += ["  ]", "}"]
    return "\n".join(lines) + "\n"


# --- compact rendering ----------------------------------------------------------

# Port names -> the paper's symbols, for the edge labels (an output port's
# name first, else the input port's; else the port name itself).
SIGNALS = {
    "state": "x = (q, v)",
    "plant_state": "x = (q, v)",
    "zeta": "ζ",
    "zeta_dot": "ζ̇",
    "zeta_desired": "ζ_d, ζ̇_d, ζ̈_d",
    "geometry": "D_LB, D_O, B",
    "tau": "τ",
    "internal_force": "f_int = N_B k_B",
    "contacts": "f_n, slip speed",
    "contact_results": "contact results",
    "geometry_pose": "poses",
    "query": "geometry query",
    "deformable_body_configuration": "deformable config.",
    "theta_dot_cmd": "θ̇ command",
    "theta_ref": "θ_ref",
    "net_actuation": "τ",
    "actuation": "τ",
    "contact_points": "Drake's p_c, f_c, m_c per pair",
    "body_poses": "body poses",
    "body_velocities": "body velocities",
}
SPLIT_TYPES = ("MultibodyPlant",)  # drawn as an outputs box (top) and an inputs box (bottom)
GEOMETRY_TYPES = ("SceneGraph",)  # not part of "the loop" (the plant's geometry round trip)
FILL = {
    "MultibodyPlant": "#dbe8f7",
    "SceneGraph": "#dbe8f7",
    "VectorLogSink": "#eeeeee",
    "MeshcatVisualizer": "#eeeeee",
}
LOOP_STYLE = 'penwidth=2.4, color="#1f4e99", fontcolor="#1f4e99"'
FONT = "DejaVu Sans"
MAX_WIDTH_IN = 16.5  # inches at 96 px: 1584 px, inside a 1600 px window


def signal_label(c: Connection) -> str:
    sym = SIGNALS.get(c.out) or SIGNALS.get(c.inp) or ("x_d" if c.out.endswith("desired_state") else c.out)
    return f"{sym} ({c.size})" if c.size is not None else sym


def branch_label(fan: list) -> str:
    """The label of one output feeding several inputs: the first that names
    the signal (an input port such as `actuation` may name it better than the
    output's own `y0`)."""
    named = [c for c in fan if SIGNALS.get(c.out) or SIGNALS.get(c.inp)]
    return signal_label(named[0] if named else fan[0])


def loop_systems(st: Structure) -> set[str]:
    """Systems on a directed cycle through a split (plant) system, not
    counting geometry systems (the scene graph)."""
    types = {s.name: s.type for s in st.systems}
    succ: dict[str, set[str]] = {}
    for c in st.connections:
        if types[c.src] not in GEOMETRY_TYPES and types[c.dst] not in GEOMETRY_TYPES:
            succ.setdefault(c.src, set()).add(c.dst)

    def reach(a):
        seen, todo = set(), [a]
        while todo:
            for b in succ.get(todo.pop(), ()):
                if b not in seen:
                    seen.add(b)
                    todo.append(b)
        return seen

    r = {name: reach(name) for name in types}
    plants = [n for n, t in types.items() if t in SPLIT_TYPES]
    return {n for n in types for p in plants if n in r[p] and p in r[n]}


@dataclass
class Layout:
    """Where each port is drawn: (system, port index) -> (node id, port id)."""

    inputs: dict[tuple[str, int], tuple[str, str]]
    outputs: dict[tuple[str, int], tuple[str, str]]
    junctions: dict[tuple[str, int], str]  # an output feeding several inputs -> its branch point

    def edges(self, st: Structure) -> set[tuple[str, str]]:
        """('node:port' or junction, 'node:port' or junction) of every edge drawn."""
        out = set()
        for c in st.connections:
            tail, head = ":".join(self.outputs[c.src, c.out_index]), ":".join(self.inputs[c.dst, c.inp_index])
            j = self.junctions.get((c.src, c.out_index))
            out |= {(tail, j), (j, head)} if j else {(tail, head)}
        return out


def layout(st: Structure) -> Layout:
    types = {s.name: s.type for s in st.systems}
    inputs, outputs, fan = {}, {}, {}
    for c in st.connections:
        fan[c.src, c.out_index] = fan.get((c.src, c.out_index), 0) + 1
        for name, idx, io, table in ((c.dst, c.inp_index, "u", inputs), (c.src, c.out_index, "y", outputs)):
            if types[name] in SPLIT_TYPES:
                table[name, idx] = (f"{name} ({'inputs' if io == 'u' else 'outputs'})", f"{io}{idx}")
            else:
                table[name, idx] = (name, f"{io}{idx}")
    junctions = {k: f"branch {n}" for n, k in enumerate(sorted(k for k, v in fan.items() if v > 1))}
    return Layout(inputs, outputs, junctions)


def _esc(text: str) -> str:
    return html.escape(text, quote=True)


def _q(node_id: str) -> str:
    return '"' + node_id.replace('"', '\\"') + '"'


def _table(
    title: str, subtitle: str, note: str, ins: list[tuple[str, str]], outs: list[tuple[str, str]], fill: str
) -> str:
    """An HTML-like label: a row of input ports (port id, text) on top, the
    header (title, type, equations), a row of output ports below."""
    head = f'<B>{_esc(title)}</B><BR/><FONT POINT-SIZE="11">{_esc(subtitle)}</FONT>'
    head += "".join(f'<BR/><FONT POINT-SIZE="11">{_esc(line)}</FONT>' for line in note.splitlines())
    header = f'<TR><TD BGCOLOR="{fill}" CELLPADDING="6">{head}</TD></TR>'

    def row(ports):
        cells = "".join(f'<TD PORT="{pid}" CELLPADDING="3">▾ {_esc(text)}</TD>' for pid, text in ports)
        return f'<TR><TD><TABLE BORDER="0" CELLBORDER="0" CELLSPACING="4"><TR>{cells}</TR></TABLE></TD></TR>'

    rows = (row(ins) if ins else "") + header + (row(outs) if outs else "")
    return f'<TABLE BORDER="1" CELLBORDER="0" CELLSPACING="0" CELLPADDING="0" COLOR="#555555">{rows}</TABLE>'


def edge_id(tail: str, head: str) -> str:
    """The SVG id of the edge tail -> head ('node:port' or a branch point)."""
    return f"e|{quote(tail, safe=':')}|{quote(head, safe=':')}"


def compact_dot(st: Structure, title: str = "") -> str:
    """The compact drawing of a structure, in Graphviz (top to bottom):
    connected ports only, split plants, a branch point per
    output feeding several inputs, the signal's symbol and size on each
    output's edge, the loop through the plant bold."""
    lay = layout(st)
    loop = loop_systems(st)
    by_name = {s.name: s for s in st.systems}
    port_names = {}
    for c in st.connections:
        port_names[c.dst, "u", c.inp_index] = c.inp
        port_names[c.src, "y", c.out_index] = c.out
    legend = '<BR/><FONT POINT-SIZE="12">bold blue: the feedback loop through the plant</FONT>' if loop else ""
    lines = [
        "digraph rolldrake {",
        "  rankdir=TB; ranksep=0.3; nodesep=0.3; newrank=true;",
        f'  size="{MAX_WIDTH_IN:g},100";  // a wider drawing is scaled down to 1600 px (labels stay >= 10 px)',
        f'  graph [fontname="{FONT}", fontsize=16, labelloc=t, label=<{_esc(title or st.name or "diagram")}{legend}>];',
        f'  node [shape=plain, fontname="{FONT}", fontsize=13];',
        f'  edge [fontname="{FONT}", fontsize=11, color="#666666", fontcolor="#333333", arrowsize=0.7];',
    ]
    # nodes: one per system, two per split system
    nodes: dict[str, dict] = {}
    for table, io in ((lay.inputs, "u"), (lay.outputs, "y")):
        for (name, idx), (nid, pid) in table.items():
            n = nodes.setdefault(nid, {"system": by_name[name], "in": {}, "out": {}})
            n["in" if io == "u" else "out"][pid] = (idx, port_names[name, io, idx])
    sources, sinks = [], []
    for nid, n in nodes.items():
        s = n["system"]
        ins = [(pid, t) for pid, (_, t) in sorted(n["in"].items(), key=lambda kv: kv[1][0])]
        outs = [(pid, t) for pid, (_, t) in sorted(n["out"].items(), key=lambda kv: kv[1][0])]
        if s.type in SPLIT_TYPES:
            title, subtitle, note = s.name, f"{s.type}: {'outputs' if outs else 'inputs'}", s.note if outs else ""
            (sources if outs else sinks).append(nid)
        else:
            title, subtitle, note = s.name, s.type, s.note
        lines.append(f"  {_q(nid)} [label=<{_table(title, subtitle, note, ins, outs, FILL.get(s.type, '#fdf3c9'))}>];")

    def edge(tail, head, attrs):
        """tail, head: (node, port) or a branch point's name."""
        t = ":".join(tail) if isinstance(tail, tuple) else tail
        h = ":".join(head) if isinstance(head, tuple) else head
        tq = f"{_q(tail[0])}:{_q(tail[1])}:s" if isinstance(tail, tuple) else _q(tail)
        hq = f"{_q(head[0])}:{_q(head[1])}:n" if isinstance(head, tuple) else _q(head)
        lines.append(f'  {tq} -> {hq} [id="{edge_id(t, h)}"{attrs}];')

    # edges: output port -> (branch point ->) input ports; the label on the output's first segment
    done = set()
    for c in st.connections:
        style = f", {LOOP_STYLE}" if c.src in loop and c.dst in loop else ""
        tail, head = lay.outputs[c.src, c.out_index], lay.inputs[c.dst, c.inp_index]
        j = lay.junctions.get((c.src, c.out_index))
        label = f", label=<&#160;{_esc(signal_label(c))}>"
        if j is None:
            edge(tail, head, label + style)
            continue
        if j not in done:
            done.add(j)
            to_loop = c.src in loop and any(
                d.dst in loop for d in st.connections if (d.src, d.out_index) == (c.src, c.out_index)
            )
            lines.append(f'  {_q(j)} [shape=point, width=0.07, label=""];')
            fan = [d for d in st.connections if (d.src, d.out_index) == (c.src, c.out_index)]
            label = f", label=<&#160;{_esc(branch_label(fan))}>"
            edge(tail, j, ", arrowhead=none" + label + (f", {LOOP_STYLE}" if to_loop else ""))
        edge(j, head, style)
    if sources:
        lines.append("  { rank=min; " + " ".join(f"{_q(n)};" for n in sources) + " }")
    if sinks:
        lines.append("  { rank=max; " + " ".join(f"{_q(n)};" for n in sinks) + " }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def full_dot(diagram) -> str:
    """Drake's complete Graphviz dump (one level deep, every port), with ids
    renumbered by first appearance (Drake names nodes by system ids, which
    depend on what the process built before) and edges sorted."""
    ids: dict[str, str] = {}

    def renumber(m):
        return m.group(1) + ids.setdefault(m.group(2), str(len(ids)))

    dot = re.sub(
        r"\b(digraph _|cluster|s)(\d+)(?=[a-z:\s\[{]|$)", renumber, diagram.GetGraphvizString(max_depth=1), flags=re.M
    )
    lines = dot.splitlines()
    it = iter(sorted(ln for ln in lines if "->" in ln))
    return "\n".join(next(it) if "->" in ln else ln for ln in lines) + "\n"


def svg_edges(svg: str) -> set[tuple[str, str]]:
    """The (tail, head) of each edge drawn in an SVG written from
    `compact_dot` ('node:port' or a branch point), from the edges' ids."""
    return {(unquote(t), unquote(h)) for t, h in re.findall(r'<g id="e\|([^"|]*)\|([^"|]*)" class="edge"', svg)}


def svg_page(svg: str, width: int = 1600) -> str:
    """An HTML page showing an SVG at its own size in a `width` px wide body,
    whose script writes into <pre id="measure"> the SVG's size and each <text>
    label's rendered box (JSON), for headless Chromium's --dump-dom."""
    inline = svg[svg.index("<svg") :]
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8">
<style>body {{ margin: 0; width: {width}px; background: white; }} pre {{ display: none; }}</style></head>
<body>
{inline}
<pre id="measure"></pre>
<script>
const svg = document.querySelector("svg"), box = svg.getBoundingClientRect();
const texts = [...svg.querySelectorAll("text")].map(t => {{
  const b = t.getBoundingClientRect();
  return {{text: t.textContent, left: b.left, right: b.right, top: b.top, bottom: b.bottom, height: b.height}};
}});
document.getElementById("measure").textContent = JSON.stringify(
  {{width: box.width, height: box.height, viewport: window.innerWidth, texts}});
</script>
</body></html>
"""
