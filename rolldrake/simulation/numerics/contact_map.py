"""Eq. 11: the force between objects as an affine map of the finger contact
forces, compiled (numba) for the control loop. The analysis (`forces.py`)
does not need it and does not import numba."""

from __future__ import annotations

import numpy as np
from numba import njit

from rolldrake.simulation.numerics.smallmat import matmul, matvec, solve


@njit(cache=True, error_model="numpy")
def object_contact_map(D_LB, D_O, M_B, h_B, DOdot_pB):
    """Eq. 11 as an affine map f_CO = C f_CB + c (needs Condition 2:
    S = D_O M^-1 D_O^T nonsingular); M_B is diagonal (eq. 8):
    C = -S^-1 D_O M^-1 D_LB^T, c = S^-1 (D_O M^-1 h_B - D_O-dot p_B-dot)."""
    rows, nB = D_O.shape
    DOMinv = np.empty((rows, nB))
    for i in range(rows):
        for k in range(nB):
            DOMinv[i, k] = D_O[i, k] / M_B[k, k]
    S = matmul(DOMinv, D_O.T.copy())
    rhs = np.empty((rows, D_LB.shape[0] + 1))
    rhs[:, :-1] = -matmul(DOMinv, D_LB.T.copy())
    rhs[:, -1] = matvec(DOMinv, h_B) - DOdot_pB
    X = solve(S, rhs)
    return X[:, :-1].copy(), X[:, -1].copy()


def object_contact_force(D_LB, D_O, M_B, f_CB, h_B=None, DOdot_pB=None):
    """The unique f_CO of eq. 11 (h_B and D_O-dot p_B-dot default to 0)."""
    h_B = np.zeros(M_B.shape[0]) if h_B is None else np.asarray(h_B, float)
    DOdot_pB = np.zeros(D_O.shape[0]) if DOdot_pB is None else np.asarray(DOdot_pB, float)
    C, c = object_contact_map(np.asarray(D_LB, float), np.asarray(D_O, float), np.asarray(M_B, float), h_B, DOdot_pB)
    return C @ f_CB + c
