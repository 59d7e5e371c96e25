"""The runs. What every run shares: `base` (the scenario fields all runs have,
the plant, the simulator loop with progress, wall-clock limit and stop, the
loggers' samples, the result), `output` (the atomic output writer), `stop`
(clean stops on a signal) and `builders` (each adds one piece of a run to a
DiagramBuilder). The runs made of them, each a builder plus its own systems:
the tracking run of Section VIII (`tracking`), the Section IX experiment
(`experiment`), the Section X lift (`lift`, its scenario `lift_scenario`, its
summary `lift_summary`) and the paper's ideal rolling model (`ideal`).

May import every simulation layer below it (plant, scenario, numerics,
systems, outputs)."""
