"""Rolling-contact constraint matrices, eqs. 1-3 and Appendix I (eqs. 29-30).

Spatial (soft-finger rolling): each contact gives four rows, the contact-point
velocity (3) and the rotation about the contact normal (1), D in R^{4x6}.
Planar (Section VIII-A): two rows, D = [[1, 0, -y], [0, 1, x]] in R^{2x3}.
Object twists are stacked as p_B = [p_B1; ...; p_Bm] with p_Bi = (x, y, phi)
planar or (v, omega) spatial.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from rolldrake.analysis.grasp import Grasp


def skew(v: np.ndarray) -> np.ndarray:
    """(v x): the skew-symmetric matrix with skew(v) @ w == cross(v, w)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def contact_block(r: np.ndarray, normal: np.ndarray | None = None) -> np.ndarray:
    """D_Bij / D_Oit for a contact at r = R_Bi ^Bi p_C relative to the centre.

    Planar (len(r) == 2): [[1, 0, -y], [0, 1, x]]  (Section VIII-A).
    Spatial: [[I_3, -(r x)], [0, e_3^T R_LB^T]] where e_3^T R_LB^T is the
    contact normal written in the world frame (eq. 1).
    """
    if len(r) == 2:
        return np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]]])
    D = np.zeros((4, 6))
    D[:3, :3] = np.eye(3)
    D[:3, 3:] = -skew(r)
    D[3, 3:] = normal
    return D


def finger_normal(grasp: Grasp, j: int) -> np.ndarray:
    """Unit contact normal of finger j, pointing into the object (the push)."""
    return -grasp.finger_contacts[j].direction


@dataclass(frozen=True)
class ConstraintMatrices:
    """D_LB (c n x k m), D_O (c r x k m), D_L, D_B = [D_LB; D_O] of eq. 3."""

    D_LB: np.ndarray
    D_O: np.ndarray

    @cached_property
    def D_B(self) -> np.ndarray:
        return np.vstack([self.D_LB, self.D_O])

    @cached_property
    def D_L(self) -> np.ndarray:
        """[I_cn; 0] in R^{(cn + cr) x cn}."""
        cn, cr = self.D_LB.shape[0], self.D_O.shape[0]
        return np.vstack([np.eye(cn), np.zeros((cr, cn))])

    @cached_property
    def DL_DB(self) -> np.ndarray:
        """[-D_L  D_B] of eq. 3 / Definition 1."""
        return np.hstack([-self.D_L, self.D_B])


def constraint_matrices(grasp: Grasp) -> ConstraintMatrices:
    """Assemble D_LB (eq. 29) and D_O (eq. 30) for the grasp's current geometry.

    Row block t of D_O holds D_Oit in the columns of object i and -D_Olt in
    those of object l (i < l), each with its own contact point; eq. 30 prints
    -D_Oit for the second block, a typo (compare the Fig. 9 example).
    """
    c, k, m = grasp.c, grasp.k, grasp.m
    D_LB = np.zeros((c * grasp.n, k * m))
    for j, fc in enumerate(grasp.finger_contacts):
        i = fc.object
        D_LB[c * j : c * j + c, k * i : k * i + k] = contact_block(
            grasp.finger_contact_point(j), finger_normal(grasp, j) if c == 4 else None
        )
    D_O = np.zeros((c * grasp.r, k * m))
    for t, oc in enumerate(grasp.object_contacts):
        r_i, r_l, n_li = grasp.object_contact_points(t)
        nrm = n_li if c == 4 else None
        D_O[c * t : c * t + c, k * oc.i : k * oc.i + k] = contact_block(r_i, nrm)
        D_O[c * t : c * t + c, k * oc.l : k * oc.l + k] = -contact_block(r_l, nrm)
    return ConstraintMatrices(D_LB=D_LB, D_O=D_O)


def object_inertia(grasp: Grasp) -> np.ndarray:
    """M_B = diag[m_B1 I, H_B1, ...] (eq. 8): discs (planar) or solid spheres."""
    blocks = []
    for o in grasp.objects:
        if grasp.dimension == 2:
            blocks.append([o.mass, o.mass, 0.5 * o.mass * o.radius**2])
        else:
            blocks.append([o.mass] * 3 + [0.4 * o.mass * o.radius**2] * 3)
    return np.diag(np.concatenate(blocks))
