"""`rolldrake models`: the shipped grasps, hands, scenarios, map and sweep specs, each by the
package://rolldrake/ name every file argument accepts, with its first comment line. Read
from the installed package (`rolldrake.inputs.paths.MODELS`), so it works from a wheel."""

from __future__ import annotations

import json

from rolldrake.inputs.paths import MODELS, PACKAGE_PREFIX

#: (kind, folder inside the models, file suffix)
KINDS = (
    ("grasp", "grasps", ".yaml"),
    ("hand", "", ".sdf"),
    ("scenario", "scenarios", ".yaml"),
    ("map spec", "maps", ".yaml"),
    ("sweep spec", "sweeps", ".yaml"),
)


def _about(path) -> str:
    """The first comment line of a shipped file ('' if none)."""
    from rolldrake.inputs.safe_yaml import clip, read_text

    for line in read_text(path).splitlines()[:20]:
        line = line.strip()
        if line.startswith("#"):
            return clip(line.lstrip("# "), 100)
        if line.startswith("<!--"):
            return clip(line.removeprefix("<!--").removesuffix("-->").strip(), 100)
    return ""


def shipped() -> list[dict]:
    """One dict per shipped model file: kind, url (package://rolldrake/...), about."""
    rows = []
    for kind, folder, suffix in KINDS:
        where = MODELS / folder if folder else MODELS
        for p in sorted(where.iterdir(), key=lambda p: p.name):
            if p.is_file() and p.name.endswith(suffix):
                name = f"{folder}/{p.name}" if folder else p.name
                rows.append({"kind": kind, "url": PACKAGE_PREFIX + name, "about": _about(p)})
    return rows


def cmd_models(args) -> int:
    rows = [r for r in shipped() if not args.kind or r["kind"].split()[0] == args.kind]
    if args.json:
        for r in rows:
            print(json.dumps(r))
        return 0
    width = max(len(r["url"]) for r in rows) if rows else 0
    for r in rows:
        print(f"{r['kind']:<10}  {r['url']:<{width}}  {r['about']}".rstrip())
    return 0


def register(sub) -> None:
    p = sub.add_parser("models", help="list the shipped grasps, hands, scenarios, map and sweep specs")
    p.add_argument("--kind", choices=("grasp", "hand", "scenario", "map", "sweep"), help="only files of this kind")
    p.add_argument("--json", action="store_true", help="one JSON object per line per file")
    p.set_defaults(func=cmd_models)
