"""Running many independent cells on Dask (`distributed`).

`dask_client` gives a client of a local cluster (one single-threaded worker
process per core, or `workers`) or of a running scheduler (`tcp://HOST:PORT`);
`run_cells` maps a cell function over a list of cells on it, in any order,
and hands back one `CellResult` per cell, in cell order. A cell that raises
or overruns its time is recorded as failed and the others go on; Ctrl-C
cancels what is left and returns what is done. Used by `rolldrake map`
(cells are chunks of grasps) and `rolldrake sweep` (cells are runs).
"""

from __future__ import annotations

import logging
import os
import sys
import threading
import time
import traceback
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from rolldrake.inputs.errors import InputError


class ClusterError(InputError):
    """The cluster named by --scheduler cannot be reached (bad input, one line)."""


@dataclass
class CellResult:
    """value: what the cell function returned (None if it failed);
    error: '' or one line (the exception, or 'timeout: ...'); wall: seconds."""

    value: Any
    error: str
    wall: float

    @property
    def ok(self) -> bool:
        return not self.error


class CellFailure(Exception):
    """Raised by a cell function for an expected failure of its cell (bad
    values, no starting pose): recorded as its message alone."""


_local = threading.local()


def deadline() -> float | None:
    """Inside a cell function: the time.perf_counter() by which the cell must
    end (None: no limit). Cell functions that can stop early should, and set
    `fn.honours_deadline = True` to keep their own result of an overrun."""
    return getattr(_local, "deadline", None)


def run_guarded(fn: Callable, cell, timeout: float | None) -> CellResult:
    """fn(cell) with exceptions and overrun turned into a failed CellResult."""
    t0 = time.perf_counter()
    _local.deadline = t0 + timeout if timeout else None
    try:
        value = fn(cell)
        err = ""
    except Exception as e:  # noqa: BLE001 - a failed cell is recorded, the sweep goes on
        value, err = None, _one_line(e)
    finally:
        _local.deadline = None
    wall = time.perf_counter() - t0
    # a cell function that stops itself at deadline() and says so in its value sets honours_deadline
    if not err and timeout and wall > timeout and not getattr(fn, "honours_deadline", False):
        value, err = None, f"timeout: the cell took {wall:.1f} s > {timeout:g} s"
    return CellResult(value, err, wall)


def _one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split())
    if isinstance(e, CellFailure):
        return msg
    where = traceback.extract_tb(e.__traceback__)[-1] if e.__traceback__ else None
    place = f" ({os.path.basename(where.filename)}:{where.lineno})" if where else ""
    return f"{type(e).__name__}: {msg}{place}" if msg else f"{type(e).__name__}{place}"


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A distributed.Client: of the scheduler at `scheduler`, or of a new
    LocalCluster with `workers` single-threaded processes (default: one per
    core). The local cluster is closed on exit."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise ClusterError(f"--scheduler {scheduler}: cannot connect ({' '.join(str(e).split())[:120]})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


class Progress:
    """A one-line progress bar on stderr (only drawn on a terminal unless forced)."""

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.label, self.done, self.failed = total, label, 0, 0
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.t0 = time.perf_counter()

    def step(self, failed: bool) -> None:
        self.done += 1
        self.failed += failed
        if self.enabled:
            bar = "#" * int(30 * self.done / max(self.total, 1))
            fail = f", {self.failed} failed" if self.failed else ""
            sys.stderr.write(
                f"\r[{bar:<30}] {self.done}/{self.total} {self.label}{fail}  {time.perf_counter() - self.t0:6.1f} s"
            )
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def run_cells(
    cells: list,
    fn: Callable,
    client,
    timeout: float | None = None,
    progress: bool | None = None,
    on_result: Callable[[int, CellResult], None] | None = None,
    label: str = "cells",
) -> tuple[list[CellResult | None], bool]:
    """fn(cell) for every cell on the client's workers.

    Returns (results in cell order, interrupted): a result is None for a cell
    not finished when Ctrl-C came. `on_result(index, result)` is called as
    each cell finishes (in completion order), e.g. to append a CSV row.
    `fn` must be importable by the workers (a module-level function)."""
    from distributed import as_completed

    results: list[CellResult | None] = [None] * len(cells)
    bar = Progress(len(cells), label, progress)
    futures = [client.submit(run_guarded, fn, cell, timeout, pure=False) for cell in cells]
    index = {f.key: k for k, f in enumerate(futures)}
    interrupted = False
    try:
        for fut in as_completed(futures):
            k = index[fut.key]
            try:
                res = fut.result()
            except Exception as e:  # noqa: BLE001 - e.g. the worker died
                res = CellResult(None, _one_line(e), float("nan"))
            results[k] = res
            bar.step(not res.ok)
            if on_result is not None:
                on_result(k, res)
    except KeyboardInterrupt:
        interrupted = True
        client.cancel([f for f in futures if not f.done()])
    finally:
        bar.close()
    return results, interrupted


def run_on_cluster(tasks: list, fn, *, client=None, scheduler=None, workers=None, **kw) -> tuple[bool, int]:
    """`run_cells(tasks, fn, ...)` on `client` (an existing distributed.Client), else on the
    scheduler at `scheduler`, else on a new local cluster of `workers` processes (closed after).
    Returns (interrupted, number of workers)."""

    def go(cl):
        nw = len(cl.scheduler_info(n_workers=-1)["workers"]) if hasattr(cl, "scheduler_info") else 0
        _, interrupted = run_cells(tasks, fn, cl, **kw)
        return interrupted, nw

    if client is not None:
        return go(client)
    with dask_client(scheduler, workers) as cl:
        return go(cl)


def run_in_process(tasks: list, fn, *, timeout=None, progress=None, on_result=None, label="cells") -> tuple[bool, int]:
    """`run_on_cluster`'s contract without a cluster: every task in the calling process on
    Dask's synchronous scheduler, one after another, for work smaller than the start-up
    of a local cluster (`grids.maps.scheduler_for`). A timeout is judged after the task
    (as `run_guarded` does). Returns (interrupted, 1)."""
    from dask.local import get_sync  # the synchronous scheduler itself: no `distributed` to import

    bar = Progress(len(tasks), label, progress)
    interrupted = False
    try:
        for k, task in enumerate(tasks):
            res = get_sync({"task": (run_guarded, fn, task, timeout)}, "task")
            bar.step(not res.ok)
            if on_result is not None:
                on_result(k, res)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
    return interrupted, 1
