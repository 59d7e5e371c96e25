"""Predictions of the paper's rigid model that the validation compares with
Drake: the objects' accelerations when the fingers' contact points are held
fixed (`kernel_acceleration`, Condition 1) and whether contact forces inside
the friction cones can produce a commanded acceleration
(`min_normal_force_needed`, a linear program in Drake's MathematicalProgram,
Condition 3). Pure analysis of a grasp: no plant, no simulation."""

from __future__ import annotations

import numpy as np
from pydrake.solvers import MathematicalProgram, Solve

from rolldrake.analysis.cones import block_diag, contact_cones
from rolldrake.analysis.constraints import constraint_matrices, object_inertia
from rolldrake.analysis.grasp import Grasp
from rolldrake.analysis.report import analyze

#: bound [N] on every cone multiplier and on the smallest normal force in `min_normal_force_needed`
FORCE_CAP = 1e3


def gravity_wrench(grasp: Grasp, gravity) -> np.ndarray:
    """F_g: gravity's force on every object (x, y, moment 0), the objects' coordinates in grasp order."""
    return np.concatenate([[o.mass * gravity[0], o.mass * gravity[1], 0.0] for o in grasp.objects])


def kernel_acceleration(grasp: Grasp, gravity) -> tuple[np.ndarray, np.ndarray]:
    """The rigid model with the fingers' contact points fixed: the objects can
    move only in Ker [D_LB; D_O] (Condition 1 fails when it is not {0});
    Lagrange's equations along it give p_B-ddot = K (K^T M_B K)^-1 K^T F_g
    from rest (rolling constraints do no work). Returns (p_B-ddot, K)."""
    cm = constraint_matrices(grasp)
    _, s, Vt = np.linalg.svd(cm.D_B)
    K = Vt[np.sum(s > 1e-9 * s.max()) :].T
    M = object_inertia(grasp)
    F = gravity_wrench(grasp, gravity)
    if K.shape[1] == 0:
        return np.zeros(3 * grasp.m), K
    return K @ np.linalg.solve(K.T @ M @ K, K.T @ F), K


def min_normal_force_needed(grasp: Grasp, zeta_ddot: np.ndarray, gravity, cap: float = FORCE_CAP) -> float:
    """The rigid model at the grasp's configuration: the largest over contact
    forces inside the friction cones (eq. 16-18, every edge lambda >= 0) that
    produce p_B-ddot = B zeta-ddot against gravity (eq. 19 with h_B = -m g)
    of the smallest normal force; -inf when no such force exists (some
    contact would have to pull)."""
    rep = analyze(grasp)
    cones = contact_cones(grasp)
    D_B = rep.matrices.D_B
    rhs = rep.M_B @ rep.motion.B @ zeta_ddot - gravity_wrench(grasp, gravity)
    A = D_B.T @ block_diag(cones)
    prog = MathematicalProgram()
    lam = prog.NewContinuousVariables(A.shape[1])
    s = prog.NewContinuousVariables(1)[0]
    prog.AddLinearEqualityConstraint(A, rhs, lam)
    prog.AddBoundingBoxConstraint(0.0, cap, lam)  # inside the cones: every edge pushes
    prog.AddBoundingBoxConstraint(-cap, cap, s)
    start = 0
    for V in cones:  # planar edges have unit normal components: a contact's normal force is the sum of its multipliers
        prog.AddLinearConstraint(sum(lam[start : start + V.shape[1]]) - s >= 0.0)
        start += V.shape[1]
    prog.AddLinearCost(-s)
    res = Solve(prog)
    return float(res.GetSolution(s)) if res.is_success() else -np.inf


def need_text(need: float, cap: float = FORCE_CAP) -> str:
    """`min_normal_force_needed`'s answer in words."""
    if need >= cap:
        return "unbounded (an internal force raises every normal force)"
    return "none (a contact would have to pull)" if not np.isfinite(need) else f"{need:.3g} N"
