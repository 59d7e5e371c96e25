"""The zeta estimator: a LeafSystem from the plant state to zeta, zeta-dot
and the current contact geometry (D_LB, D_O of eq. 3, B of eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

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
        self._nq = plant.num_positions()
        E_B = selection_matrix(grasp, tuple(zeta))
        self._zeta_idx = np.argmax(E_B, axis=1)
        self._I_M = len(zeta)
        self._obj_q = np.array([d.q + k for d in hand.objects for k in range(3)])
        self._obj_v = np.array([d.v + k for d in hand.objects for k in range(3)])
        self._zeta_q, self._zeta_v = self._obj_q[self._zeta_idx], self._obj_v[self._zeta_idx]
        self._fq1 = np.array([f.joint_q[0] for f in hand.fingers])
        self._fq2 = np.array([f.joint_q[1] for f in hand.fingers])
        self._fv = np.array([v for f in hand.fingers for v in f.joint_v])
        self._o1 = np.array([f.o1 for f in hand.fingers])
        self._yaw = np.array([f.yaw for f in hand.fingers])
        self._l1 = np.array([f.l1 for f in hand.fingers])[:, None]
        self._fobj = np.array([fc.object for fc in grasp.finger_contacts])
        self._R = np.array([o.radius for o in grasp.objects])
        self._pi = np.array([oc.i for oc in grasp.object_contacts], dtype=int)
        self._pl = np.array([oc.l for oc in grasp.object_contacts], dtype=int)
        m, r, n = grasp.m, grasp.r, grasp.n
        self._rhs = np.vstack([np.zeros((2 * r, self._I_M)), np.eye(self._I_M)])
        # S = [D_O; E_B] (eq. 5 with E_L = 0); the D_O rows are written in place
        self._S = np.vstack([np.zeros((2 * r, 3 * m)), E_B])
        # flat indices of the non-constant entries of D_LB (2n x 3m) and D_O in S:
        # block [[1, 0, -y], [0, 1, x]] at rows 2j.., columns 3i..
        cols = 3 * m
        j, i = np.arange(n), self._fobj
        self._lb_one = np.r_[2 * j * cols + 3 * i, (2 * j + 1) * cols + 3 * i + 1]
        self._lb_y = 2 * j * cols + 3 * i + 2
        self._lb_x = (2 * j + 1) * cols + 3 * i + 2
        t = np.arange(r)
        self._o_one_i = np.r_[2 * t * cols + 3 * self._pi, (2 * t + 1) * cols + 3 * self._pi + 1]
        self._o_one_l = np.r_[2 * t * cols + 3 * self._pl, (2 * t + 1) * cols + 3 * self._pl + 1]
        self._o_y = np.r_[2 * t * cols + 3 * self._pi + 2, 2 * t * cols + 3 * self._pl + 2]
        self._o_x = np.r_[(2 * t + 1) * cols + 3 * self._pi + 2, (2 * t + 1) * cols + 3 * self._pl + 2]
        self._S.flat[self._o_one_i] = 1.0
        self._S.flat[self._o_one_l] = -1.0
        self._Ri, self._Rl = self._R[self._pi, None], self._R[self._pl, None]
        self._shape_LB = (2 * n, cols)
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
        D_LB = np.zeros(self._shape_LB)
        D_LB.flat[self._lb_one] = 1.0
        D_LB.flat[self._lb_y] = -r[:, 1]
        D_LB.flat[self._lb_x] = r[:, 0]
        d = c[self._pi] - c[self._pl]
        n_O = d / np.sqrt((d * d).sum(axis=1))[:, None]
        # object i sees the contact at -R_i n_O, object l at +R_l n_O; the l block is negated
        r_i, r_l = -self._Ri * n_O, self._Rl * n_O
        S = self._S.copy()
        S.flat[self._o_y] = np.r_[-r_i[:, 1], r_l[:, 1]]
        S.flat[self._o_x] = np.r_[r_i[:, 0], -r_l[:, 0]]
        D_O = S[: 2 * len(d)]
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
        """zeta = E_B p_B (eq. 27), read straight from the state."""
        output.SetFromVector(self.state_input.Eval(context)[self._zeta_q])

    def _calc_zeta_dot(self, context, output):
        output.SetFromVector(self.state_input.Eval(context)[self._nq + self._zeta_v])
