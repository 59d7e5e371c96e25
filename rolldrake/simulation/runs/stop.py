"""Stopping a run cleanly on SIGINT (Ctrl-C) or SIGTERM: the signal handler
only records the signal; `RunChecks` ends the simulation at its next log
sample and `tracking.write_outputs` stops between two files, so no file is
left half-written and no exception crosses Drake's C++ code."""

from __future__ import annotations

import os
import signal

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Counts the stop signals received since `install`; `signum` is the
    first one (0: none). A third signal gets the default action (a run stuck
    somewhere that never reaches a check can still be killed)."""

    def __init__(self):
        self.signum, self.count, self._previous = 0, 0, {}

    def __bool__(self) -> bool:
        return self.count > 0

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum else ""

    @property
    def exit_status(self) -> int:
        """128 + the signal number: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum

    def _handle(self, signum, frame) -> None:
        self.count += 1
        self.signum = self.signum or signum
        if self.count >= 3:
            self.restore()
            os.kill(os.getpid(), signum)

    def install(self) -> StopRequest:
        """Handle SIGINT and SIGTERM (main thread only) until `restore`."""
        for s in SIGNALS:
            self._previous[s] = signal.signal(s, self._handle)
        return self

    def restore(self) -> None:
        for s, h in self._previous.items():
            signal.signal(s, h)
        self._previous = {}

    def ignore_from_now(self) -> None:
        """The command is done (outputs complete, exit status decided): later
        signals are ignored, so that one arriving while the interpreter shuts
        down (Meshcat's server thread, pydrake) neither prints a traceback nor
        kills the process with a status that would call the run interrupted."""
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        self._previous = {}

    def message(self, t: float) -> str:
        return f"interrupted by {self.name} at t = {t:.3f} s"
