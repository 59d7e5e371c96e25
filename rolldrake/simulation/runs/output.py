"""A run's output directory, the same for every run: the old outputs cleared
before the inputs are read (`clear_outputs`), then log.npz, summary.json and
the run's own files (plots, replay.html) each written to a temporary name and
renamed (`write_run_outputs`), so that a reader never sees half a file and a
signal while writing ends the writing between two files. `write_atomic`,
`write_text` and `write_staged` write one file (or a writer's set of files)
the same way (validation.json, validation.md and the validation plots)."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from rolldrake.simulation.runs.base import RunResult


def clear_outputs(out_dir: Path, names) -> None:
    """Remove the outputs a run writes (and temporary files a killed run may
    have left) from out_dir, so that nothing of an older run is taken for
    this one's."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        return
    for name in names:
        (out_dir / name).unlink(missing_ok=True)
    for tmp in out_dir.glob(".*.tmp-*"):
        tmp.unlink(missing_ok=True)


def write_atomic(path: Path, write) -> None:
    """write(tmp) to a temporary name in the same directory, then rename it
    to path: a reader sees the old file, no file, or the whole new file."""
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: Path, text: str) -> None:
    """`write_atomic` of a text file."""
    write_atomic(path, lambda p: p.write_text(text))


def write_staged(out_dir: Path, write) -> list[str]:
    """Files whose names the writer chooses (validation plots): write(dir)
    writes them into a fresh hidden directory in out_dir and returns their
    names; each is then renamed into out_dir, as `write_atomic` does."""
    out_dir = Path(out_dir)
    staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=out_dir))
    try:
        names = write(staging)
        for name in names:
            os.replace(staging / name, out_dir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return names


def write_run_outputs(result: RunResult, out_dir: Path, steps: list, stop=None) -> list[str]:
    """log.npz and summary.json, then each (name, write(path)) of `steps`,
    each written to a temporary name and renamed. A signal on `stop` (a
    stop.StopRequest) that arrives while they are written ends the writing
    after the current file (log.npz and summary.json are always written);
    summary.json then says so. Returns the names written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = dict(result.summary)
    # signals the run has already answered (it ended as interrupted); any other is one while writing
    seen = stop.count if stop is not None and summary["interrupted"] else 0

    def write_summary(extra=None):
        write_text(out_dir / "summary.json", json.dumps({**summary, **(extra or {})}, indent=2) + "\n")

    def save_log(p):
        with open(p, "wb") as f:
            np.savez(f, **result.log)

    write_atomic(out_dir / "log.npz", save_log)
    write_summary()
    written = ["log.npz", "summary.json"]
    for k, (name, write) in enumerate(steps):
        if stop is not None and stop.count > seen:
            # the simulation's failure stays as it was; the summary says what is missing
            missing = ", ".join(n for n, _ in steps[k:])
            write_summary(
                {
                    "interrupted": True,
                    "outputs_interrupted": f"{stop.name} while writing the outputs; not written: {missing}",
                }
            )
            break
        write_atomic(out_dir / name, write)
        written.append(name)
    return written
