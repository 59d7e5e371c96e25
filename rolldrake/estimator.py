"""The zeta estimator: a LeafSystem from the plant state to zeta, zeta-dot
and the current contact geometry (D_LB, D_O of eq. 3, B of eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from .grasp import Grasp
from .hand import HandModel
from .motion import selection_matrix
from .smallmat import solve


@dataclass(slots=True)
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


@njit(cache=True, error_model="numpy")
def planar_geometry(q, v, obj_q, obj_v, fq1, fq2, fv, o1, yaw, l1, fobj, R, pi, pl, zeta_idx):
    """The planar grasp at state (q, v). Finger j's pad (link-2 x axis at angle
    psi_j) touches disc i = fobj[j] at P_j = c_i + R_i u_j, u_j = -(pad normal);
    discs i, l touch on their line of centres, n_O from l into i. D_LB and D_O
    are eq. 3's planar blocks [[1, 0, -r_y], [0, 1, r_x]]; B solves eq. 6 with
    E_L = 0: [D_O; E_B] B = [0; I]."""
    n, m, r = fobj.size, R.size, pi.size
    I_M = zeta_idx.size
    p_B, pdot_B = q[obj_q], v[obj_v]
    u, P, o2, pad_dir = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    pad_s = np.empty(n)
    D_LB = np.zeros((2 * n, 3 * m))
    for j in range(n):
        a1 = yaw[j] + q[fq1[j]]
        psi = a1 + q[fq2[j]]
        o2[j, 0], o2[j, 1] = o1[j, 0] + l1[j] * np.cos(a1), o1[j, 1] + l1[j] * np.sin(a1)
        ex, ey = np.cos(psi), np.sin(psi)
        pad_dir[j, 0], pad_dir[j, 1] = ex, ey
        u[j, 0], u[j, 1] = ey, -ex
        i = fobj[j]
        rx, ry = R[i] * ey, -R[i] * ex
        P[j, 0], P[j, 1] = p_B[3 * i] + rx, p_B[3 * i + 1] + ry
        pad_s[j] = (P[j, 0] - o2[j, 0]) * ex + (P[j, 1] - o2[j, 1]) * ey
        D_LB[2 * j, 3 * i], D_LB[2 * j, 3 * i + 2] = 1.0, -ry
        D_LB[2 * j + 1, 3 * i + 1], D_LB[2 * j + 1, 3 * i + 2] = 1.0, rx
    S = np.zeros((2 * r + I_M, 3 * m))
    n_O = np.empty((r, 2))
    for t in range(r):
        i, l = pi[t], pl[t]
        dx, dy = p_B[3 * i] - p_B[3 * l], p_B[3 * i + 1] - p_B[3 * l + 1]
        d = np.sqrt(dx * dx + dy * dy)
        nx, ny = dx / d, dy / d
        n_O[t, 0], n_O[t, 1] = nx, ny
        # object i sees the contact at r_i = -R_i n_O, object l at r_l = +R_l n_O; the l block is negated
        S[2 * t, 3 * i], S[2 * t, 3 * i + 2] = 1.0, R[i] * ny
        S[2 * t + 1, 3 * i + 1], S[2 * t + 1, 3 * i + 2] = 1.0, -R[i] * nx
        S[2 * t, 3 * l], S[2 * t, 3 * l + 2] = -1.0, R[l] * ny
        S[2 * t + 1, 3 * l + 1], S[2 * t + 1, 3 * l + 2] = -1.0, -R[l] * nx
    rhs = np.zeros((2 * r + I_M, I_M))
    for k in range(I_M):
        S[2 * r + k, zeta_idx[k]] = 1.0
        rhs[2 * r + k, k] = 1.0
    B = solve(S, rhs)
    D_O = S[: 2 * r].copy()
    return p_B, pdot_B, v[fv], u, P, o2, pad_dir, pad_s, n_O, D_LB, D_O, B, p_B[zeta_idx], pdot_B[zeta_idx]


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
        self._fv = np.array([v for f in hand.fingers for v in f.joint_v])
        self._o1 = np.array([f.o1 for f in hand.fingers], float)
        self._consts = (
            self._obj_q,
            self._obj_v,
            np.array([f.joint_q[0] for f in hand.fingers]),
            np.array([f.joint_q[1] for f in hand.fingers]),
            self._fv,
            self._o1,
            np.array([f.yaw for f in hand.fingers], float),
            np.array([f.l1 for f in hand.fingers], float),
            np.array([fc.object for fc in grasp.finger_contacts]),
            np.array([o.radius for o in grasp.objects], float),
            np.array([oc.i for oc in grasp.object_contacts], dtype=np.int64),
            np.array([oc.l for oc in grasp.object_contacts], dtype=np.int64),
            self._zeta_idx,
        )
        if 2 * grasp.r + self._I_M != 3 * grasp.m:
            raise ValueError(f"zeta selection: [D_O; E_B] must be square (2r + I_M = 3m), got {2 * grasp.r + self._I_M} x {3 * grasp.m}")
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.geometry_output = self.DeclareAbstractOutputPort(
            "geometry", lambda: AbstractValue.Make(None), self._calc_geometry
        )
        self.zeta_output = self.DeclareVectorOutputPort("zeta", self._I_M, self._calc_zeta)
        self.zeta_dot_output = self.DeclareVectorOutputPort("zeta_dot", self._I_M, self._calc_zeta_dot)

    def geometry(self, x: np.ndarray) -> GraspGeometry:
        """The geometry for plant state x (also usable outside a Diagram)."""
        p_B, pdot_B, theta_dot, u, P, o2, pad_dir, pad_s, n_O, D_LB, D_O, B, zeta, zeta_dot = planar_geometry(
            x[: self._nq], x[self._nq :], *self._consts
        )
        return GraspGeometry(p_B, pdot_B, theta_dot, u, P, self._o1, o2, pad_dir, pad_s, n_O, D_LB, D_O, B, zeta, zeta_dot)

    def zeta_of(self, x: np.ndarray) -> np.ndarray:
        """zeta = E_B p_B (eq. 27) of plant state(s) x (states as columns);
        the loggers record the plant state, and zeta is read from it."""
        return x[self._zeta_q]

    def _calc_geometry(self, context, output):
        output.set_value(self.geometry(self.state_input.Eval(context)))

    def _calc_zeta(self, context, output):
        """zeta = E_B p_B (eq. 27), read straight from the state."""
        output.SetFromVector(self.zeta_of(self.state_input.Eval(context)))

    def _calc_zeta_dot(self, context, output):
        output.SetFromVector(self.state_input.Eval(context)[self._nq + self._zeta_v])
