"""The zeta estimator: a LeafSystem from the plant state to zeta, zeta-dot
and the current contact geometry (D_LB, D_O of eq. 3, B of eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from .constraints import contact_block
from .grasp import Grasp
from .hand import HandModel
from .motion import selection_matrix


@dataclass
class GraspGeometry:
    """The grasp as it is now. Contact points are recomputed from the current
    state every time: a disc touches a pad at the foot of the perpendicular
    from its centre to the pad line, and another disc on the line of centres."""

    p_B: np.ndarray  # (x, y, phi) per object, stacked
    pdot_B: np.ndarray
    theta_dot: np.ndarray  # finger joint rates, finger by finger
    u: np.ndarray  # n x 2: disc centre -> finger contact point (unit)
    contact_W: np.ndarray  # n x 2: finger contact points
    o1: np.ndarray  # n x 2: finger joint-1 origins
    o2: np.ndarray  # n x 2: finger joint-2 origins (link 2)
    pad_dir: np.ndarray  # n x 2: e(psi), link-2 x axis (along the pad)
    pad_s: np.ndarray  # n: contact point along each pad, link-2 x coordinate
    n_O: np.ndarray  # r x 2: normal of each object contact, from l into i
    D_LB: np.ndarray
    D_O: np.ndarray
    B: np.ndarray
    zeta: np.ndarray
    zeta_dot: np.ndarray


class ZetaEstimator(LeafSystem):
    """Input `plant_state`; outputs `zeta`, `zeta_dot` (I_M) and `geometry`."""

    def __init__(self, plant, hand: HandModel, grasp: Grasp, zeta: tuple[str, ...]):
        super().__init__()
        self._grasp = grasp
        self._nq = plant.num_positions()
        E_B = selection_matrix(grasp, tuple(zeta))
        self._zeta_idx = np.argmax(E_B, axis=1)
        self._I_M = len(zeta)
        self._obj_q = np.array([d.q + k for d in hand.objects for k in range(3)])
        self._obj_v = np.array([d.v + k for d in hand.objects for k in range(3)])
        self._fq1 = np.array([f.joint_q[0] for f in hand.fingers])
        self._fq2 = np.array([f.joint_q[1] for f in hand.fingers])
        self._fv = np.array([v for f in hand.fingers for v in f.joint_v])
        self._o1 = np.array([f.o1 for f in hand.fingers])
        self._yaw = np.array([f.yaw for f in hand.fingers])
        self._l1 = np.array([f.l1 for f in hand.fingers])[:, None]
        self._fobj = np.array([fc.object for fc in grasp.finger_contacts])
        self._R = np.array([o.radius for o in grasp.objects])
        self._pairs = [(oc.i, oc.l) for oc in grasp.object_contacts]
        m, r = grasp.m, grasp.r
        self._rhs = np.vstack([np.zeros((2 * r, self._I_M)), np.eye(self._I_M)])
        self._S = np.vstack([np.zeros((2 * r, 3 * m)), E_B])
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.geometry_output = self.DeclareAbstractOutputPort(
            "geometry", lambda: AbstractValue.Make(None), self._calc_geometry
        )
        self.zeta_output = self.DeclareVectorOutputPort("zeta", self._I_M, self._calc_zeta)
        self.zeta_dot_output = self.DeclareVectorOutputPort("zeta_dot", self._I_M, self._calc_zeta_dot)

    def geometry(self, x: np.ndarray) -> GraspGeometry:
        """The geometry for plant state x (also usable outside a Diagram)."""
        q, v = x[: self._nq], x[self._nq :]
        p_B, pdot_B = q[self._obj_q], v[self._obj_v]
        c = p_B.reshape(-1, 3)[:, :2]
        a1 = self._yaw + q[self._fq1]
        psi = a1 + q[self._fq2]
        o2 = self._o1 + self._l1 * np.column_stack([np.cos(a1), np.sin(a1)])
        pad_dir = np.column_stack([np.cos(psi), np.sin(psi)])
        u = np.column_stack([pad_dir[:, 1], -pad_dir[:, 0]])  # -(pad normal)
        r = self._R[self._fobj, None] * u
        P = c[self._fobj] + r
        n, m = len(psi), len(c)
        D_LB = np.zeros((2 * n, 3 * m))
        for j, i in enumerate(self._fobj):
            D_LB[2 * j : 2 * j + 2, 3 * i : 3 * i + 3] = contact_block(r[j])
        D_O = np.zeros((2 * len(self._pairs), 3 * m))
        n_O = np.zeros((len(self._pairs), 2))
        for t, (i, l) in enumerate(self._pairs):
            d = c[i] - c[l]
            n_O[t] = d / np.hypot(d[0], d[1])
            D_O[2 * t : 2 * t + 2, 3 * i : 3 * i + 3] = contact_block(-self._R[i] * n_O[t])
            D_O[2 * t : 2 * t + 2, 3 * l : 3 * l + 3] = -contact_block(self._R[l] * n_O[t])
        S = self._S.copy()
        S[: D_O.shape[0]] = D_O
        B = np.linalg.solve(S, self._rhs)  # eq. 6 with E_L = 0: [D_O; E_B] B = [0; I]
        return GraspGeometry(
            p_B=p_B,
            pdot_B=pdot_B,
            theta_dot=v[self._fv],
            u=u,
            contact_W=P,
            o1=self._o1,
            o2=o2,
            pad_dir=pad_dir,
            pad_s=((P - o2) * pad_dir).sum(axis=1),
            n_O=n_O,
            D_LB=D_LB,
            D_O=D_O,
            B=B,
            zeta=p_B[self._zeta_idx],
            zeta_dot=pdot_B[self._zeta_idx],
        )

    def _calc_geometry(self, context, output):
        output.set_value(self.geometry(self.state_input.Eval(context)))

    def _calc_zeta(self, context, output):
        output.SetFromVector(self.geometry_output.Eval(context).zeta)

    def _calc_zeta_dot(self, context, output):
        output.SetFromVector(self.geometry_output.Eval(context).zeta_dot)
