"""The zeta estimator: a LeafSystem from the plant state to zeta, zeta-dot
and the current contact geometry (D_LB, D_O, B of eqs. 3 and 6)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from .constraints import constraint_matrices
from .grasp import Grasp, GraspObject
from .hand import HandModel
from .motion import Motion, motion, selection_matrix


@dataclass
class GraspGeometry:
    """The grasp as it is now. Contact points are recomputed from the current
    state every time: a disc touches a pad at the foot of the perpendicular
    from its centre, and another disc on the line of centres."""

    p_B: np.ndarray  # (x, y, phi) per object
    pdot_B: np.ndarray
    u: np.ndarray  # n x 2: disc centre -> finger contact point (unit)
    pad_s: np.ndarray  # n: contact point along each pad (link-2 x coordinate)
    contact_W: np.ndarray  # n x 2: finger contact points in the world
    D_LB: np.ndarray
    D_O: np.ndarray
    B: np.ndarray
    zeta: np.ndarray
    zeta_dot: np.ndarray
    grasp: Grasp  # the grasp description at this instant


class ZetaEstimator(LeafSystem):
    """Input `plant_state`; outputs `zeta`, `zeta_dot` (I_M) and `geometry`."""

    def __init__(self, hand: HandModel, grasp: Grasp, zeta: tuple[str, ...]):
        super().__init__()
        self._hand, self._grasp, self._zeta = hand, grasp, tuple(zeta)
        self._E_B = selection_matrix(grasp, self._zeta)
        self._I_M = len(zeta)
        n_x = max(max(f.joint_q) for f in hand.fingers) + 1 + 3 * len(hand.objects)
        self._nq = n_x
        self.state_input = self.DeclareVectorInputPort("plant_state", 2 * n_x)
        self.geometry_output = self.DeclareAbstractOutputPort(
            "geometry", lambda: AbstractValue.Make(None), self._calc_geometry
        )
        self.zeta_output = self.DeclareVectorOutputPort("zeta", self._I_M, self._calc_zeta)
        self.zeta_dot_output = self.DeclareVectorOutputPort("zeta_dot", self._I_M, self._calc_zeta_dot)

    def geometry(self, x: np.ndarray) -> GraspGeometry:
        """The geometry for plant state x (also usable outside a Diagram)."""
        hand, g = self._hand, self._grasp
        q, v = x[: self._nq], x[self._nq :]
        p_B = np.concatenate([q[d.q : d.q + 3] for d in hand.objects])
        pdot_B = np.concatenate([v[d.v : d.v + 3] for d in hand.objects])
        objects = tuple(
            dataclasses.replace(o, position=p_B[3 * i : 3 * i + 2].copy()) for i, o in enumerate(g.objects)
        )
        u = np.zeros((g.n, 2))
        s = np.zeros(g.n)
        P = np.zeros((g.n, 2))
        fingers = []
        for j, (f, fc) in enumerate(zip(hand.fingers, g.finger_contacts)):
            o2, psi = f.pad(q[f.joint_q[0]], q[f.joint_q[1]])
            n_pad = np.array([-np.sin(psi), np.cos(psi)])
            u[j] = -n_pad
            c = objects[fc.object].position
            P[j] = c + objects[fc.object].radius * u[j]
            s[j] = (P[j] - o2) @ np.array([np.cos(psi), np.sin(psi)])
            fingers.append(dataclasses.replace(fc, direction=u[j].copy()))
        now = dataclasses.replace(g, objects=objects, finger_contacts=tuple(fingers))
        cm = constraint_matrices(now)
        mo: Motion = motion(now, cm, self._I_M)
        zeta = self._E_B @ p_B
        return GraspGeometry(
            p_B=p_B,
            pdot_B=pdot_B,
            u=u,
            pad_s=s,
            contact_W=P,
            D_LB=cm.D_LB,
            D_O=cm.D_O,
            B=mo.B,
            zeta=zeta,
            zeta_dot=self._E_B @ pdot_B,
            grasp=now,
        )

    def _calc_geometry(self, context, output):
        output.set_value(self.geometry(self.state_input.Eval(context)))

    def _geom(self, context) -> GraspGeometry:
        return self.geometry_output.Eval(context)

    def _calc_zeta(self, context, output):
        output.SetFromVector(self._geom(context).zeta)

    def _calc_zeta_dot(self, context, output):
        output.SetFromVector(self._geom(context).zeta_dot)
