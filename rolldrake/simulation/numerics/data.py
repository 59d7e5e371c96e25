"""The named data the compiled kernels pass to each other (numba takes and
returns `typing.NamedTuple`s of arrays): the grasp's constants, built once
(`grasp_consts`); the grasp's geometry at one state (`kernels.grasp_geometry`);
eq. 26's terms; the controller's gains; the squeeze QP's settings.

Fingers are stored finger by finger in flat arrays: finger j's joints are
k = start[j] .. start[j + 1] - 1. A field's type (dtype, number of
dimensions, contiguity, writability) is part of the compiled signature: keep
them as built here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class GraspConsts(NamedTuple):
    """What the kernels know of a plant, its hand and the grasp (`grasp_consts`)."""

    nq: int  # plant positions: a state is x = [q (nq), v]
    obj_q: np.ndarray  # 3m: the discs' (x, y, phi) in q, grasp order
    obj_v: np.ndarray  # 3m: the same in v
    fq: np.ndarray  # finger joints in q, flat finger by finger
    fv: np.ndarray  # finger joints in v
    start: np.ndarray  # n + 1: finger j's joints are start[j] .. start[j + 1] - 1
    base: np.ndarray  # n x 3: (x, y, angle) of each finger's first joint frame in the world
    links: np.ndarray  # joints x 3: joint k's moving frame to the next joint's (the last: the distal link's)
    fobj: np.ndarray  # n: the disc finger j touches
    R: np.ndarray  # m: disc radii
    pi: np.ndarray  # r: object contact t is between discs pi[t] and pl[t]
    pl: np.ndarray  # r
    act_of_fv: np.ndarray  # the actuator of each finger joint
    nu: int  # actuators


def grasp_consts(plant, hand, grasp) -> GraspConsts:
    """The kernels' constants of a finalized plant, its `Hand` and the `Grasp`."""
    order = {int(v): a for a, v in enumerate(hand.actuated_v)}
    fv = hand.finger_v
    return GraspConsts(
        nq=int(plant.num_positions()),
        obj_q=hand.object_q,
        obj_v=hand.object_v,
        fq=hand.finger_q,
        fv=fv,
        start=hand.start,
        base=np.array([f.base for f in hand.fingers], float),
        links=np.concatenate([f.links for f in hand.fingers]).astype(float),
        fobj=np.array([fc.object for fc in grasp.finger_contacts], np.int64),
        R=np.array([o.radius for o in grasp.objects], float),
        pi=np.array([oc.i for oc in grasp.object_contacts], np.int64),
        pl=np.array([oc.l for oc in grasp.object_contacts], np.int64),
        act_of_fv=np.array([order[int(v)] for v in fv], np.int64),
        nu=int(plant.num_actuators()),
    )


class GraspGeometry(NamedTuple):
    """The grasp as it is now. Contact points are recomputed from the current
    state every time: a disc touches a pad at the foot of the perpendicular
    from its centre to the pad line, and another disc on the line of centres.
    Finger arrays are flat, finger by finger (Hand.start)."""

    p_B: np.ndarray  # (x, y, phi) per object, stacked
    pdot_B: np.ndarray
    theta_dot: np.ndarray  # finger joint rates
    u: np.ndarray  # n x 2: disc centre -> finger contact point (unit)
    contact_W: np.ndarray  # n x 2: finger contact points
    o: np.ndarray  # joints x 2: joint origins
    pad_origin: np.ndarray  # n x 2: distal link frame origins
    pad_dir: np.ndarray  # n x 2: e(psi), distal x axis (along the pad)
    pad_s: np.ndarray  # n: contact point along each pad, distal x coordinate
    n_O: np.ndarray  # r x 2: normal of each object contact, from l into i
    D_LB: np.ndarray  # 2n x 3m (eq. 3)
    D_O: np.ndarray  # 2r x 3m (eq. 3)
    B: np.ndarray  # 3m x I_M (eq. 6)
    zeta: np.ndarray  # I_M (eq. 27)
    zeta_dot: np.ndarray


def empty_geometry() -> GraspGeometry:
    """A GraspGeometry of empty arrays with the types `grasp_geometry` returns
    (to compile a kernel that takes one before the run)."""
    v, M = np.zeros(0), np.zeros((0, 2))
    return GraspGeometry(v, v, v, M, M, M, M, M, v, M, M, M, M, v, v)


class Eq26Terms(NamedTuple):
    """What eq. 25 needs from eq. 26 (`kernels.eq26`)."""

    Jc: np.ndarray  # 2 x joints: J_j side by side (eq. 23)
    JbarT: np.ndarray  # 2 x joints: Jbar_j^T side by side, the dynamically consistent inverse
    W: np.ndarray  # I_M x 2n: B^T D_LB^T
    F: np.ndarray  # I_M (eq. 26)
    M_B: np.ndarray  # 3m x 3m: the discs' block of M
    h_B: np.ndarray  # 3m: their block of C v - tau_g


class Gains(NamedTuple):
    """The controller's gains: eq. 26's K_P, K_V (per zeta), and the joint-space
    PD of a redundant finger's self-motion (`kernels.self_motion_torque`)."""

    kp: np.ndarray  # I_M
    kv: np.ndarray  # I_M
    kp_self: float
    kv_self: float


class Squeeze(NamedTuple):
    """The squeeze QP's friction coefficients and settings (`kernels.qp_constraints`)."""

    mu: np.ndarray  # n: friction of each finger contact
    mu_O: np.ndarray  # r: friction of each object contact
    min_normal: float  # least normal force of every contact [N]
    friction_margin: float  # the contacts stay in the cones of friction friction_margin * mu
    tangential_weight: float  # weight of the squared tangential forces in the cost


class SampleLimits(NamedTuple):
    """What the run's checks allow at one logged sample (`kernels.check_sample`)."""

    pad_lo: np.ndarray  # n: each contact point's least position along its pad [m]
    pad_hi: np.ndarray  # n: and its greatest
    divergence: float  # largest |zeta - zeta_d|
    slip_threshold: float  # largest slip speed of a contact [m/s]
