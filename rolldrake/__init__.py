"""rolldrake: rolling-based manipulation of several objects at once
(Harada, Kaneko, Tsuji), analysed and simulated with Drake.

Packages, bottom to top: `rolldrake.inputs` (reading files), `rolldrake.analysis`
(grasps, Conditions 1-3), `rolldrake.simulation` (the Drake runs), `rolldrake.grids`
(maps and sweeps on Dask), `rolldrake.cli` (the `rolldrake` command); `rolldrake.api` has the runs as
Python functions (`track`, `experiment`, `lift`, `validate`)."""

__all__ = [
    "Grasp",
    "GraspError",
    "Report",
    "__version__",
    "analyze",
    "experiment",
    "lift",
    "load_grasp",
    "map_conditions",
    "simulate_sweep",
    "track",
    "validate",
]


def __getattr__(name):
    """The analysis names and __version__, made on first use: `import
    rolldrake` imports nothing, so that the command is in its own code (and
    answers a Ctrl-C in one line) before the heavy imports (pydrake)."""
    if name in ("Grasp", "GraspError", "Report", "analyze", "load_grasp"):
        from rolldrake import analysis

        return getattr(analysis, name)
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            globals()["__version__"] = version("rolldrake")
        except PackageNotFoundError:  # running from a source tree that is not installed
            globals()["__version__"] = "0+unknown"
        return globals()["__version__"]
    if name == "map_conditions":  # the map and sweep APIs import Dask and pandas only when asked for
        from rolldrake.grids.maps import map_conditions

        return map_conditions
    if name == "simulate_sweep":
        from rolldrake.grids.sweeps import simulate_sweep

        return simulate_sweep
    if name in ("track", "experiment", "lift", "validate"):  # the runs (rolldrake.api) import pydrake when asked for
        from rolldrake import api

        return getattr(api, name)
    raise AttributeError(f"module 'rolldrake' has no attribute {name!r}")
