"""What a run draws: tracking.png (`tracking_plot`), lift.png (`lift_plot`)
and block diagrams from a Diagram's structure (`block_diagram`). They read
logs and structures, never build a run.

May import `analysis` and the simulation layers below it."""
