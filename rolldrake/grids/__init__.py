"""Grids of many independent cells on Dask: the spec grammar both read
(`spec`: paths, axes, SpecError), the condition maps (`maps`), the
tracking sweeps (`sweeps`), the Section X lift sweep (`lift_sweep`), the
cluster engine that runs their cells (`cluster`) and their pictures (`plots`).

May import `inputs`, `analysis` and `simulation`; only `cli` and the
top-level API import it."""
