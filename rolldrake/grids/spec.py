"""The grammar of map and sweep specs: paths into YAML mappings
(`objects[0].radius`, `finger_contacts[1].angle_deg`), the varied axes
(`{from, to, steps}` or `{values}`, with linked paths), the spec files'
reading and their errors (`SpecError`). Used by `maps` and `sweeps`."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rolldrake.inputs.errors import InputError
from rolldrake.inputs.limits import MAP_CELL_BYTES, MAX_CELLS, MAX_GRID_BYTES, MAX_PARAMETERS
from rolldrake.inputs.paths import resolve
from rolldrake.inputs.safe_yaml import load_yaml, shown


class SpecError(InputError):
    """A map or sweep spec is invalid; one line 'FILE: FIELD: problem'."""


@dataclass
class Axis:
    """A varied parameter: its path and its values."""

    path: str
    values: list
    # other paths set from this one: (path, scale, offset), value = offset + scale * this
    links: tuple = ()


_TOKEN = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_]*)|\[([^\]]*)\]")


def parse_path(path: str) -> list:
    """'finger_contacts[0].angle_deg' -> ['finger_contacts', 0, 'angle_deg'];
    [key] may hold any key, e.g. initial_error[left.phi]."""
    tokens, pos = [], 0
    for m in _TOKEN.finditer(path):
        if m.start() != pos or (pos == 0 and path.startswith(".")):
            raise ValueError("not a path like a.b[0].c")
        name, br = m.group(1), m.group(2)
        tokens.append(name if name is not None else (int(br) if re.fullmatch(r"-?\d+", br) else br))
        pos = m.end()
    if pos != len(path) or not tokens:
        raise ValueError("not a path like a.b[0].c")
    return tokens


def get_path(data, tokens):
    for t in tokens:
        if isinstance(t, int):
            if not isinstance(data, list) or not -len(data) <= t < len(data):
                raise KeyError(t)
        elif not isinstance(data, dict) or t not in data:
            raise KeyError(t)
        data = data[t]
    return data


def set_path(data, tokens, value):
    """A copy of `data` with the value at `tokens` replaced (containers along
    the path copied, the rest shared)."""
    if not tokens:
        return value
    t = tokens[0]
    new = list(data) if isinstance(data, list) else dict(data)
    new[t] = set_path(data[t] if (isinstance(data, list) or t in data) else {}, tokens[1:], value)
    return new


#: optional numeric fields of a grasp file that a map may set though the file leaves them out
OPTIONAL_NUMBERS = {("object_friction",), ("patch_radius",), ("finger_contacts", "*", "friction")}


def check_grasp_path(base: dict, path: str, fail) -> list:
    try:
        tokens = parse_path(path)
    except ValueError as e:
        fail(f"vary.{path}", str(e))
    try:
        value = get_path(base, tokens)
    except KeyError:
        pattern = tuple("*" if isinstance(t, int) else t for t in tokens)
        try:
            parent_ok = isinstance(get_path(base, tokens[:-1]), dict)
        except KeyError:
            parent_ok = False
        if pattern in OPTIONAL_NUMBERS and parent_ok:
            return tokens
        fail(f"vary.{path}", "unknown path in the grasp file")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        fail(f"vary.{path}", f"is not a number in the grasp file (it is {value!r:.40})")
    return tokens


def parse_axes(vary, fail, numeric: bool = True, cell_bytes: int = MAP_CELL_BYTES, kind: str = "map") -> list[Axis]:
    """The `vary:` mapping: path -> {from, to, steps} or {values: [...]}; at most MAX_CELLS
    cells, and at most MAX_GRID_BYTES of them at `cell_bytes` each (limits.py)."""
    if not isinstance(vary, dict) or not vary:
        fail("vary", "expected a mapping of 1 to 3 paths, each {from, to, steps} or {values: [...]}")
    if len(vary) > MAX_PARAMETERS:
        fail("vary", f"{len(vary)} parameters; a spec varies 1 to {MAX_PARAMETERS}")
    axes = []
    for path, r in vary.items():
        where = f"vary.{path}"
        if not isinstance(r, dict):
            fail(where, f"expected {{from, to, steps}} or {{values: [...]}}, got {r!r:.40}")
        links = _links(r.get("link", []), where, fail)
        r = {k: v for k, v in r.items() if k != "link"}
        if "values" in r:
            if set(r) != {"values"}:
                fail(where, "give either values or from/to/steps")
            vals = r["values"]
            if not isinstance(vals, list) or not vals:
                fail(f"{where}.values", "empty range: expected a non-empty list")
            for k, v in enumerate(vals):
                if numeric and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
                    fail(f"{where}.values[{k}]", f"expected a finite number, got {v!r}")
            axes.append(Axis(str(path), list(vals), links))
            continue
        for key in r:
            if key not in ("from", "to", "steps"):
                fail(f"{where}.{key}", "unknown field (from, to, steps or values)")
        for key in ("from", "to", "steps"):
            if key not in r:
                fail(f"{where}.{key}", "missing field")
        lo, hi, steps = r["from"], r["to"], r["steps"]
        for key, v in (("from", lo), ("to", hi)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                fail(f"{where}.{key}", f"expected a finite number, got {v!r}")
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            fail(f"{where}.steps", f"empty range: steps must be an integer >= 1, got {steps!r}")
        if steps > 1 and lo == hi:
            fail(where, f"empty range: from equals to ({lo}) with {steps} steps")
        if steps > MAX_CELLS:
            fail(f"{where}.steps", f"{steps} steps, more than the limit of {MAX_CELLS} cells")
        axes.append(Axis(str(path), [float(v) for v in np.linspace(lo, hi, steps)], links))
    if (cells := math.prod(len(a.values) for a in axes)) > MAX_CELLS:
        fail("vary", f"{cells} cells, more than the limit of {MAX_CELLS}")
    if (need := cells * cell_bytes) > MAX_GRID_BYTES:
        fail(
            "vary",
            f"{cells} cells would take about {need / 2**30:.1f} GiB, more than the limit of "
            f"{MAX_GRID_BYTES / 2**30:g} GiB (MAX_GRID_BYTES: at most {MAX_GRID_BYTES // cell_bytes} cells "
            f"of a {kind})",
        )
    return axes


def _links(raw, where, fail) -> tuple:
    """link: [{path, scale: 1, offset: 0}, ...]: paths set to offset + scale * value."""
    if not isinstance(raw, list):
        fail(f"{where}.link", "expected a list of {path, scale, offset}")
    out = []
    for k, item in enumerate(raw):
        w = f"{where}.link[{k}]"
        if not isinstance(item, dict) or not isinstance(item.get("path"), str):
            fail(w, "expected {path: ..., scale: 1, offset: 0}")
        for key in item:
            if key not in ("path", "scale", "offset"):
                fail(f"{w}.{key}", "unknown field (path, scale, offset)")
        nums = []
        for key, default in (("scale", 1.0), ("offset", 0.0)):
            v = item.get(key, default)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                fail(f"{w}.{key}", f"expected a finite number, got {v!r}")
            nums.append(float(v))
        out.append((item["path"], *nums))
    return tuple(out)


def load_yaml_spec(path) -> tuple[dict, str]:
    """A map or sweep spec's data, read by the shared safe loader (`rolldrake.inputs.safe_yaml`)."""
    path = path if isinstance(path, str) else Path(path)  # a package:// URL stays a URL
    data, _ = load_yaml(path, SpecError, kind="spec")
    return data, shown(path)


def resolve_relative(url: str, spec_source: str) -> Path:
    """A package:// URL, an absolute path, a path relative to the current
    directory, or (if that does not exist) relative to the spec's directory."""
    p = resolve(url)
    if url.startswith("package://") or p.is_absolute() or p.exists():
        return p
    alt = resolve(spec_source).parent / p
    return alt if alt.exists() else p


def cell_dict(base: dict, token_lists: list, values) -> dict:
    d = base
    for tokens, v in zip(token_lists, values):
        d = set_path(d, tokens, float(v))
    return d
