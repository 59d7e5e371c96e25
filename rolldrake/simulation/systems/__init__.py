"""The Drake LeafSystems of a run: the zeta estimator (`estimator`), the eq. 25
controller (`controller`), the eq. 28 velocity servo (`velocity_servo`), the
contact monitor (`monitor`), the run's failure rules (`checks`) and the
contact recorder of the validation (`recorder`).

May import `analysis`, `plant`, `scenario` and `numerics`."""
