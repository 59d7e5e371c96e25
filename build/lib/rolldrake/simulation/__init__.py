"""The Drake simulation: the plant with hand and discs, the zeta estimator,
the eq. 25 controller, the contact monitor (LeafSystems), the builders that
add them to a DiagramBuilder, and the tracking run assembled from them."""
