"""A run's starting state: the objects at zeta_d(0) + initial_error, still
touching where the grasp says they touch, and each pad tangent to its object
at the grasp's contact angle."""

from __future__ import annotations

import numpy as np

from rolldrake.analysis.grasp import Grasp
from rolldrake.analysis.motion import selection_matrix
from rolldrake.inputs.errors import InputError
from rolldrake.simulation.plant.hand import Hand


def object_poses(grasp: Grasp, zeta: tuple[str, ...], target: np.ndarray) -> np.ndarray:
    """p_B (x, y, phi per object) with E_B p_B = target and every listed pair
    touching, |c_i - c_l| = r_i + r_l, nearest to the grasp's own poses
    (phi = 0): Newton's method with minimum-norm steps. Under Condition 2 the
    I_M + r equations leave r coordinates free, which stay where they were
    (for Fig. 3(c): x_B2 follows from the contact, phi_B2 = 0). InputError
    (one line) when no such placement exists or two objects would overlap."""
    E_B = selection_matrix(grasp, zeta)
    p = np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    pairs = [(oc.i, oc.l, grasp.objects[oc.i].radius + grasp.objects[oc.l].radius) for oc in grasp.object_contacts]
    for _ in range(50):
        res = [E_B @ p - target]
        J = [E_B]
        for i, l, d in pairs:
            delta = p[3 * i : 3 * i + 2] - p[3 * l : 3 * l + 2]
            dist = np.linalg.norm(delta)
            row = np.zeros(p.size)
            row[3 * i : 3 * i + 2], row[3 * l : 3 * l + 2] = delta / dist, -delta / dist
            res.append([dist - d])
            J.append(row[None])
        res = np.concatenate(res)
        if np.abs(res).max() < 1e-13:
            break
        p = p - np.linalg.lstsq(np.vstack(J), res, rcond=None)[0]
    else:
        raise InputError("the objects cannot be placed at this zeta while keeping their contacts")
    for a in range(grasp.m):
        for b in range(a + 1, grasp.m):
            gap = (
                np.linalg.norm(p[3 * a : 3 * a + 2] - p[3 * b : 3 * b + 2])
                - grasp.objects[a].radius
                - grasp.objects[b].radius
            )
            if gap < -1e-9:
                raise InputError(
                    f"objects {grasp.objects[a].name!r} and {grasp.objects[b].name!r} would overlap by {-gap:.3g} m"
                )
    return p


def initial_state(plant, hand: Hand, grasp: Grasp, p_B: np.ndarray) -> np.ndarray:
    """Plant state at rest with the objects at p_B and each finger's pad
    tangent to its object at the grasp's contact angle, by inverse kinematics
    from the finger's nominal posture (zero penetration); HandError when a pad
    cannot take its posture."""
    q = np.zeros(plant.num_positions())
    q[hand.object_q] = p_B
    for f, fc in zip(hand.fingers, grasp.finger_contacts):
        i = fc.object
        c = p_B[3 * i : 3 * i + 2]
        u = fc.direction
        q[f.q] = f.pad_tangent_ik(c + grasp.objects[i].radius * u, -u, f.q_nominal)  # HandError: no such posture
    return np.concatenate([q, np.zeros(plant.num_velocities())])
