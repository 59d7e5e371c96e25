"""Send SIGINT or SIGTERM to `rolldrake track` at many moments (start-up,
simulation, output writing, after the end) and check every outcome: exit
status, one line on stderr, no temporary file, log.npz and summary.json
readable and agreeing, every other output whole (docs/decisions/stopping-runs.md).

    python scripts/signal_sweep.py --duration 0.5 --delays 0.5 1 2 3 4 5 6 7 8 9 10
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def outcome(out: Path, proc: subprocess.Popen, stderr: str, sig: int) -> str:
    lines = stderr.strip().splitlines()
    left = sorted(p.name for p in out.glob(".*")) if out.exists() else []
    if left:
        return f"BAD: temporary files left {left}"
    if proc.returncode == 0:
        phase = "after the end"
    elif proc.returncode == 128 + sig:
        phase = None
    else:
        return f"BAD: exit {proc.returncode}: {stderr.strip()[:200]}"
    if phase is None and len(lines) != 1:
        return f"BAD: {len(lines)} lines on stderr: {stderr[:300]}"
    if phase is None and lines[0].endswith("while starting"):
        return (
            "start-up (imports): nothing written"
            if not out.exists() or not any(out.iterdir())
            else "BAD: files after start-up interrupt"
        )
    summary = json.loads((out / "summary.json").read_text())
    log = np.load(out / "log.npz")
    if not np.isclose(summary["t_end"], log["t"][-1]):
        return "BAD: summary and log disagree"
    if (out / "replay.html").exists() and not (out / "replay.html").read_text().rstrip().endswith("</html>"):
        return "BAD: replay.html truncated"
    if (out / "tracking.png").exists():
        import matplotlib.image

        matplotlib.image.imread(out / "tracking.png")
    files = ", ".join(sorted(p.name for p in out.iterdir()))
    if phase is None:
        phase = "output writing" if "outputs_interrupted" in summary else "simulation"
    return f"{phase}: t_end {summary['t_end']:.3f} s, interrupted {summary['interrupted']}, files {files}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", default="0.5")
    ap.add_argument("--contact", default="point")
    ap.add_argument("--signal", default="SIGINT", choices=("SIGINT", "SIGTERM"))
    ap.add_argument("--delays", type=float, nargs="+", default=[0.5, 1, 2, 3, 4, 5, 6, 7, 8])
    args = ap.parse_args()
    sig = getattr(signal, args.signal)
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for k, delay in enumerate(args.delays):
            out = Path(tmp) / f"run{k}"
            cmd = [
                sys.executable,
                "-m",
                "rolldrake",
                "track",
                "--duration",
                args.duration,
                "--contact",
                args.contact,
                "--out",
                str(out),
            ]
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
            time.sleep(delay)
            if proc.poll() is None:
                proc.send_signal(sig)
            _, stderr = proc.communicate(timeout=300)
            result = outcome(out, proc, stderr, sig)
            bad += result.startswith("BAD")
            print(f"{args.signal} at {delay:5.2f} s: exit {proc.returncode}: {result}", flush=True)
    print(f"{len(args.delays)} runs, {bad} bad")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
