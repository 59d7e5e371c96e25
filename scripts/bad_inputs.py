#!/usr/bin/env python
"""Try the grid commands (`map`, `sweep`, `lift --sweep`) and the file arguments of the
others as a hostile user would, each case a subprocess in its own session: special and
broken files named by a spec, bad --scheduler addresses (loopback only: a closed port and a
silent socket this script listens on), --workers 10000, grids too big for memory, an --out
whose outputs are directories, a busy Dask dashboard port, Ctrl-C to the process group,
SIGTERM and SIGINT to the process. Records per case: exit status, stderr lines, the first of
them, seconds, whether it hung (killed after --hang seconds), whether a traceback was
printed, the processes of its session still alive after it ended, and for a signal whether
the partial CSV is there. Writes docs/data/bad_inputs.json (rendered into
docs/generated/bad_inputs.md by scripts/gen_docs.py).

    python scripts/bad_inputs.py [--only SUBSTRING ...] [--hang 60] [--json docs/data/bad_inputs.json]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIG3C = "package://rolldrake/grasps/fig3c.yaml"
FIG6 = "package://rolldrake/scenarios/fig6.yaml"
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n" for p, c in zip("abcdefgh", "bcdefghi")
)
SPECIAL = {
    "a FIFO": lambda d: _fifo(d / "fifo.yaml"),
    "/dev/zero": lambda d: "/dev/zero",
    "an alias bomb": lambda d: _write(d / "bomb.yaml", BOMB),
    "not UTF-8": lambda d: _write(d / "latin1.yaml", b"friction: 0.5 # \xe9t\xe9\n"),
}


def _write(p: Path, data) -> str:
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(p)


def _fifo(p: Path) -> str:
    if not p.exists():
        os.mkfifo(p)
    return str(p)


def _map_spec(d: Path, grasp=FIG3C, vary="friction: {from: 0.1, to: 1.0, steps: 4}") -> str:
    return _write(d / "map.yaml", f"grasp: {grasp}\nvary:\n  {vary}\n")


def _sweep_spec(d: Path, scenario=FIG6, vary="grasp.friction: {values: [0.5]}", sets="{duration: 0.05}") -> str:
    return _write(d / "sweep.yaml", f"scenario: {scenario}\nset: {sets}\nvary:\n  {vary}\n")


def _scenario(d: Path, **fields) -> str:
    lines = [f"{k}: {v}" for k, v in fields.items()]
    return _write(d / "scenario.yaml", "\n".join(lines) + "\n")


def _shipped_with(d: Path, name: str, **fields) -> str:
    """A shipped scenario with some top-level fields replaced (values as YAML text)."""
    keep = [
        ln for ln in (ROOT / "models" / "scenarios" / name).read_text().splitlines() if ln.split(":")[0] not in fields
    ]
    return _write(d / name, "\n".join(keep + [f"{k}: {v}" for k, v in fields.items()]) + "\n")


def _lift_scenario(d: Path, **fields) -> str:
    return _shipped_with(d, "lift.yaml", **fields)


def _silent(env):
    return f"tcp://127.0.0.1:{env['silent_port']}"


def _closed(env):
    return f"tcp://127.0.0.1:{env['closed_port']}"


#: a lift sweep of 16 cells (long enough to be signalled while it runs)
LIFT_GRID = ["--angles", "190,200,205,210,215,220,225,230", "--frictions", "0.4,0.8", "--forces", "5"]

#: (case, expected exit, argv builder (dir, env) -> args after `rolldrake`, signal (sig, to group, delay) or None,
#:  a CSV that must be there after a signal)
CASES: list[tuple] = []
for what, make in SPECIAL.items():
    CASES += [
        (f"map spec is {what}", 2, lambda d, e, m=make: ["map", m(d), "--out", str(d / "o")], None, None),
        (f"map grasp is {what}", 2, lambda d, e, m=make: ["map", _map_spec(d, m(d)), "--out", str(d / "o")],
         None, None),
        (f"sweep spec is {what}", 2, lambda d, e, m=make: ["sweep", m(d), "--out", str(d / "o")], None, None),
        (f"sweep scenario is {what}", 2, lambda d, e, m=make: ["sweep", _sweep_spec(d, m(d)), "--out", str(d / "o")],
         None, None),
        (f"sweep scenario's grasp is {what}", 2,
         lambda d, e, m=make: ["sweep", _sweep_spec(d, _scenario(d, grasp=m(d))), "--out", str(d / "o")], None, None),
        (f"lift --sweep scenario is {what}", 2,
         lambda d, e, m=make: ["lift", "--sweep", "--scenario", m(d), "--out", str(d / "o")], None, None),
        (f"analyze grasp is {what}", 2, lambda d, e, m=make: ["analyze", m(d)], None, None),
    ]  # fmt: skip
CASES += [
    ("sweep scenario's hand is a FIFO", 2,
     lambda d, e: ["sweep", _sweep_spec(d, _scenario(d, hand=_fifo(d / "hand.sdf"))), "--out", str(d / "o")],
     None, None),
    ("sweep set: hand is a FIFO", 2,
     lambda d, e: ["sweep", _sweep_spec(d, sets=f"{{duration: 0.05, hand: {_fifo(d / 'hand.sdf')}}}"),
                   "--out", str(d / "o")], None, None),
    ("experiment hand is a FIFO", 2,
     lambda d, e: ["experiment", "--scenario", _shipped_with(d, "sec9.yaml", hand=_fifo(d / "hand.sdf")),
                   "--out", str(d / "o")], None, None),
    ("lift log_period 1e-9", 2,
     lambda d, e: ["lift", "--scenario", _lift_scenario(d, log_period="1.0e-9"), "--out", str(d / "o")], None, None),
    ("lift --sweep log_period 1e-9", 2,
     lambda d, e: ["lift", "--sweep", "--scenario", _lift_scenario(d, log_period="1.0e-9"), "--out", str(d / "o")],
     None, None),
    ("map --scheduler ''", 2, lambda d, e: ["map", _map_spec(d), "--scheduler", "", "--out", str(d / "o")], None, None),
    ("map --scheduler garbage", 2,
     lambda d, e: ["map", _map_spec(d), "--scheduler", "no such:://x", "--out", str(d / "o")], None, None),
    ("map --scheduler closed port", 2,
     lambda d, e: ["map", _map_spec(d), "--scheduler", _closed(e), "--out", str(d / "o")], None, None),
    ("map --scheduler silent server", 2,
     lambda d, e: ["map", _map_spec(d), "--scheduler", _silent(e), "--out", str(d / "o")], None, None),
    ("sweep --scheduler silent server", 2,
     lambda d, e: ["sweep", _sweep_spec(d), "--scheduler", _silent(e), "--out", str(d / "o")], None, None),
    ("lift --sweep --scheduler ''", 2,
     lambda d, e: ["lift", "--sweep", "--scheduler", "", "--out", str(d / "o")], None, None),
    ("lift --sweep --scheduler silent server", 2,
     lambda d, e: ["lift", "--sweep", "--scheduler", _silent(e), "--out", str(d / "o")], None, None),
    ("map --workers 10000", 2, lambda d, e: ["map", _map_spec(d), "--workers", "10000", "--out", str(d / "o")],
     None, None),
    ("sweep --workers 10000", 2, lambda d, e: ["sweep", _sweep_spec(d), "--workers", "10000", "--out", str(d / "o")],
     None, None),
    ("lift --sweep --workers 10000", 2, lambda d, e: ["lift", "--sweep", "--workers", "10000", "--out", str(d / "o")],
     None, None),
    ("map of 9.9 million cells (memory)", 2,
     lambda d, e: ["map", _map_spec(d, vary="friction: {from: 0.1, to: 1.0, steps: 215}\n"
                   "  finger_contacts[0].angle_deg: {from: 200, to: 250, steps: 215}\n"
                   "  objects[0].mass: {from: 0.1, to: 1.0, steps: 214}"), "--out", str(d / "o")], None, None),
    ("sweep of 9.9 million cells (memory)", 2,
     lambda d, e: ["sweep", _sweep_spec(d, vary="grasp.friction: {from: 0.1, to: 1.0, steps: 215}\n"
                   "  kp: {from: 500, to: 1500, steps: 215}\n  kv: {from: 10, to: 30, steps: 214}"),
                   "--out", str(d / "o")], None, None),
    ("lift --sweep of 1e8 cells", 2,
     lambda d, e: ["lift", "--sweep", "--angles", ",".join(str(150 + k * 0.08) for k in range(1000)),
                   "--frictions", ",".join(str(0.1 + k * 0.001) for k in range(1000)),
                   "--forces", "1,2,3,4,5,6,7,8,9,10",
                   "--out", str(d / "o")], None, None),
    ("map --out/map.csv is a directory", 2,
     lambda d, e: [(d / "o" / "map.csv").mkdir(parents=True), "map", _map_spec(d), "--out", str(d / "o")][1:],
     None, None),
    ("map --out/summary.json is a directory", 2,
     lambda d, e: [(d / "o" / "summary.json").mkdir(parents=True), "map", _map_spec(d), "--out", str(d / "o")][1:],
     None, None),
    ("sweep --out/sweep.csv is a directory", 2,
     lambda d, e: [(d / "o" / "sweep.csv").mkdir(parents=True), "sweep", _sweep_spec(d), "--out", str(d / "o")][1:],
     None, None),
    ("map with port 8787 busy", 0, lambda d, e: ["map", _map_spec(d), "--workers", "1", "--out", str(d / "o")],
     None, None),
    ("analyze package:// grasp", 0, lambda d, e: ["analyze", FIG3C], None, None),
    ("models", 0, lambda d, e: ["models"], None, None),
    ("map Ctrl-C to the group", 130,
     lambda d, e: ["map", _map_spec(d, vary="friction: {from: 0.1, to: 1.0, steps: 1000}\n"
                   "  finger_contacts[0].angle_deg: {from: 200, to: 250, steps: 2000}"), "--workers", "1",
                   "--out", str(d / "o")], (signal.SIGINT, True, 20.0), "o/map.csv"),
    ("map SIGTERM", 143,
     lambda d, e: ["map", _map_spec(d, vary="friction: {from: 0.1, to: 1.0, steps: 1000}\n"
                   "  finger_contacts[0].angle_deg: {from: 200, to: 250, steps: 2000}"), "--workers", "1",
                   "--out", str(d / "o")], (signal.SIGTERM, False, 20.0), "o/map.csv"),
    ("sweep Ctrl-C to the group", 130,
     lambda d, e: ["sweep", _sweep_spec(d, vary="grasp.friction: {values: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8]}",
                                      sets="{hand: \"\", duration: 3}"),
                   "--workers", "1", "--out", str(d / "o")], (signal.SIGINT, True, 15.0), "o/sweep.csv"),
    ("lift --sweep SIGINT", 130,
     lambda d, e: ["lift", "--sweep", *LIFT_GRID, "--workers", "1",
                   "--out", str(d / "o")], (signal.SIGINT, False, 15.0), "o/sweep.csv"),
    ("lift --sweep SIGTERM to the group", 143,
     lambda d, e: ["lift", "--sweep", *LIFT_GRID, "--workers", "1",
                   "--out", str(d / "o")], (signal.SIGTERM, True, 15.0), "o/sweep.csv"),
]  # fmt: skip


def session_processes(sid: int) -> list[int]:
    """Pids of live processes of session `sid` (the case's: it was started with start_new_session)."""
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":  # fields[3]: the session id (field 6 of proc(5))
            out.append(int(p.name))
    return out


def run_case(case, env, hang: float) -> dict:
    name, expected, argv_of, sig, csv = case
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        argv = [str(a) for a in argv_of(d, env)]
        cmd = ["nice", "-n", "10", sys.executable, "-m", "rolldrake", *argv]
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=d, start_new_session=True,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )  # fmt: skip
        hung = False
        try:
            if sig is not None:
                signum, group, delay = sig
                try:
                    proc.wait(delay)
                except subprocess.TimeoutExpired:
                    (os.killpg if group else os.kill)(proc.pid, signum)
            out, err = proc.communicate(timeout=hang)
        except subprocess.TimeoutExpired:
            hung = True
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
        wall = time.perf_counter() - t0
        time.sleep(0.5)
        left = [] if hung else session_processes(proc.pid)  # a hung case's were killed with it
        for pid in left:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        lines = err.strip().splitlines()
        rec = {
            "case": name,
            "command": " ".join(argv[:2]) if argv[0] == "lift" else argv[0],
            "exit": None if hung else proc.returncode,
            "expected": expected,
            "lines": len(lines),
            "first_line": (lines[0] if lines else "").replace(tmp, "DIR")[:160],
            "seconds": round(wall, 1),
            "hung": hung,
            "traceback": "Traceback" in err,
            "leftover_processes": len(left),
        }
        if sig is not None:
            rec["signal"] = signal.Signals(sig[0]).name + (" to the group" if sig[1] else "")
            rec["partial_csv"] = (d / csv).is_file()
        ok_lines = rec["lines"] == 1 if expected else rec["lines"] == 0
        rec["clean"] = (
            not hung and rec["exit"] == expected and ok_lines and not rec["traceback"] and not left
            and rec.get("partial_csv", True)
        )  # fmt: skip
        return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", default=[])
    ap.add_argument("--hang", type=float, default=60.0, help="seconds after which a case counts as hung")
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "data" / "bad_inputs.json")
    a = ap.parse_args(argv)
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(16)  # accepts connections (the kernel's backlog) and never answers
    closed = socket.socket()
    closed.bind(("127.0.0.1", 0))  # bound, not listening: a connection is refused
    busy = socket.socket()
    busy.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        busy.bind(("127.0.0.1", 8787))  # Dask's default dashboard port taken
        busy.listen(1)
    except OSError:
        pass  # already in use: the case holds anyway
    env = {"silent_port": silent.getsockname()[1], "closed_port": closed.getsockname()[1]}
    rows = []
    for case in CASES:
        if a.only and not any(s in case[0] for s in a.only):
            continue
        rec = run_case(case, env, a.hang)
        rows.append(rec)
        mark = "ok " if rec["clean"] else "BAD"
        left_text = f", {rec['leftover_processes']} left" if rec["leftover_processes"] else ""
        print(
            f"{mark} {rec['case']}: exit {rec['exit']}, {rec['lines']} lines, {rec['seconds']} s"
            f"{', HUNG' if rec['hung'] else ''}{', traceback' if rec['traceback'] else ''}"
            f"{left_text}"
            f"{'' if rec.get('partial_csv', True) else ', no partial CSV'}: {rec['first_line'][:110]}",
            flush=True,
        )
    counts = {
        "tried": len(rows),
        "clean": sum(r["clean"] for r in rows),
        "tracebacks": sum(r["traceback"] for r in rows),
        "hangs": sum(r["hung"] for r in rows),
        "leftover_processes": sum(r["leftover_processes"] for r in rows),
    }
    print(json.dumps(counts))
    if not a.only:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        doc = {"measured_with": "python scripts/bad_inputs.py", "hang_seconds": a.hang, "counts": counts, "cases": rows}
        a.json.write_text(json.dumps(doc, indent=1) + "\n")
    return 0 if counts["clean"] == counts["tried"] else 1


if __name__ == "__main__":
    sys.exit(main())
