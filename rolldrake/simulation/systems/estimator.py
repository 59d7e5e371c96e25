"""The zeta estimator: a LeafSystem from the plant state to zeta, zeta-dot
and the current contact geometry (D_LB, D_O of eq. 3, B of eq. 6), for any
planar grasp (`kernels.grasp_geometry`)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from rolldrake.analysis.grasp import Grasp, GraspError
from rolldrake.analysis.motion import selection_matrix
from rolldrake.simulation.numerics.data import GraspGeometry, grasp_consts
from rolldrake.simulation.numerics.kernels import grasp_geometry
from rolldrake.simulation.plant.hand import Hand


class ZetaEstimator(LeafSystem):
    """Input `plant_state`; outputs `zeta`, `zeta_dot` (I_M) and `geometry`."""

    def __init__(self, plant, hand: Hand, grasp: Grasp, zeta: tuple[str, ...]):
        super().__init__()
        if 2 * grasp.r + len(zeta) != 3 * grasp.m:
            raise GraspError(
                "zeta selection: [D_O; E_B] must be square (2r + I_M = 3m), "
                f"got {2 * grasp.r + len(zeta)} x {3 * grasp.m}"
            )
        self._nq = plant.num_positions()
        self._zeta_idx = np.argmax(selection_matrix(grasp, tuple(zeta)), axis=1).astype(np.int64)
        self._zeta_q, self._zeta_v = hand.object_q[self._zeta_idx], hand.object_v[self._zeta_idx]
        self.consts = grasp_consts(plant, hand, grasp)  # the kernels' GraspConsts
        self._consts_t = tuple(self.consts)  # as a plain tuple, which numba types faster
        I_M = len(zeta)
        self.diagram_note = "ζ = E_B p_B (eq. 27)\nD_LB, D_O (eq. 3), B (eq. 6)"
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.geometry_output = self.DeclareAbstractOutputPort(
            "geometry", lambda: AbstractValue.Make(None), self._calc_geometry
        )
        self.zeta_output = self.DeclareVectorOutputPort("zeta", I_M, self._calc_zeta)
        self.zeta_dot_output = self.DeclareVectorOutputPort("zeta_dot", I_M, self._calc_zeta_dot)

    def geometry(self, x: np.ndarray) -> GraspGeometry:
        """The geometry for plant state x (also usable outside a Diagram)."""
        return GraspGeometry._make(grasp_geometry(x, self._consts_t, self._zeta_idx))

    def pad_s_of(self, x: np.ndarray) -> np.ndarray:
        """Where each contact point lies along its pad (distal x), at state x."""
        return self.geometry(x).pad_s

    def zeta_of(self, x: np.ndarray) -> np.ndarray:
        """zeta = E_B p_B (eq. 27) of plant state(s) x (states as columns);
        the loggers record the plant state, and zeta is read from it."""
        return x[self._zeta_q]

    def _calc_geometry(self, context, output):
        output.set_value(self.geometry(self.state_input.Eval(context)))

    def _calc_zeta(self, context, output):
        output.SetFromVector(self.zeta_of(self.state_input.Eval(context)))

    def _calc_zeta_dot(self, context, output):
        output.SetFromVector(self.state_input.Eval(context)[self._nq + self._zeta_v])
