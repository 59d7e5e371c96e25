"""Exit statuses, and the one wrapper every command runs in (`answer`): bad
input, an unwritable --out, a signal and a bug each get one line on stderr
and their own exit status."""

from __future__ import annotations

import os
import signal
import sys
import tempfile
import time
import traceback
from contextlib import contextmanager

from rolldrake.inputs.errors import InputError
from rolldrake.inputs.safe_yaml import clip

#: Bad input (a file, a flag, an unwritable --out): 'error: FILE: FIELD: problem'.
EXIT_BAD_INPUT = 2
#: An unexpected exception (a bug in rolldrake, not bad input): EX_SOFTWARE of sysexits.h.
EXIT_BUG = 70
#: Stopped by a signal: 128 + its number, as a shell reports it.
EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130: Ctrl-C
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143


class OutputError(InputError):
    """An output directory cannot be written: 'OUT: cannot write the outputs (reason)'."""


@contextmanager
def writing(out, what: str = "write the outputs"):
    """An OSError inside is an OutputError '{out}: cannot {what} ({reason})'."""
    try:
        yield
    except OSError as e:
        raise OutputError(f"{out}: cannot {what} ({e.strerror})") from None


def check_outputs(out, names) -> None:
    """Before a long command runs: --out is a directory (or not there yet) and none of the
    output files it will write is a directory (OutputError, one line)."""
    from pathlib import Path

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: cannot write the outputs (--out is a file, not a directory)")
    for name in names:
        if (out / name).is_dir():
            raise OutputError(f"{out}: cannot write the outputs ({out / name} is a directory)")
    if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        raise OutputError(f"{out}: cannot write the outputs (no permission to write in it)")


def answer(args) -> int:
    """Run the command `args.func(args)` and turn what escapes it into one
    line on stderr: bad input (an InputError, the one base class of it) 'error: ...',
    exit 2; a KeyboardInterrupt (Ctrl-C, or a third signal during a run)
    'interrupted', exit 130 or 128 + the run's first signal; anything else,
    a plain ValueError too, a bug (`report_bug`, exit 70)."""
    try:
        return args.func(args)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as e:
        stop = getattr(args, "stop", None)
        if not stop:  # a grid command's or another's signal (`grids.cluster.SignalGuard`), or a plain Ctrl-C
            signum = getattr(e, "signum", None)
            print(f"interrupted by {signal.Signals(signum).name}" if signum else "interrupted", file=sys.stderr)
            return 128 + signum if signum else EXIT_INTERRUPTED
        out = getattr(args, "out", None)
        print(f"interrupted by {stop.name}{f'; outputs may be missing from {out}' if out else ''}", file=sys.stderr)
        return stop.exit_status
    except Exception as e:
        return report_bug(e, args.command)


def report_bug(exc: BaseException, context: str = "") -> int:
    """Write the full traceback to a file and print one line naming it; returns EXIT_BUG."""
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    when = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    head = f"rolldrake {context or ' '.join(map(repr, sys.argv))}\n{when}\n\n"
    try:
        fd, path = tempfile.mkstemp(prefix="rolldrake-bug-", suffix=".txt")
        with os.fdopen(fd, "w") as f:
            f.write(head + text)
        where = f"full report in {path}"
    except OSError:
        where = "no report could be written"
    print(
        f"error: internal error (a bug, not bad input){' in ' + clip(context, 60) if context else ''}: "
        f"{type(exc).__name__}: {clip(str(exc), 100)}; {where}",
        file=sys.stderr,
    )
    return EXIT_BUG
