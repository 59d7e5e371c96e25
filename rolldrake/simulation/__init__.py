"""The Drake simulation, in layers (bottom to top; each imports only those below it):

- `plant`: the physical model built with the plant's API: objects, hand files,
  generated hands, the Section X hand and table, initial poses;
- `scenario`: the typed scenario dataclasses every run reads from YAML;
- `numerics`: the control loop's arithmetic compiled with numba (kernels,
  squeeze QP, planar dynamics) and the numpy references that define it;
- `systems`: the LeafSystems: zeta estimator, eq. 25 controller, eq. 28
  velocity servo, contact monitor, run checks, contact recorder;
- `outputs`: tracking.png, lift.png and block-diagram drawing;
- `runs`: builders and the runs made of them: track, experiment, lift, ideal;
- `validation`: `rolldrake validate`, the analysis checked against the runs;
- `diagrams`: the Diagram of each run by name (for `rolldrake diagram`).

May import `inputs` and `analysis`; never imported by them."""
