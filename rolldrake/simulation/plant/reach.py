"""Reachable ranges: how far each zeta component can move alone from the
grasp's configuration before a check of `workspace.check_workspace` fails
(joint limit, pad end, near-singular or unreachable finger posture, objects
that cannot be placed), by continuation and bisection
(docs/decisions/workspace-check.md)."""

from __future__ import annotations

import numpy as np

from rolldrake.analysis.grasp import Grasp
from rolldrake.inputs.errors import InputError
from rolldrake.simulation.plant.hand import Hand
from rolldrake.simulation.plant.workspace import (
    finger_report,
    measure,
    motion_samples,
    rolled_poses,
    start_posture,
    step_posture,
)

#: The search's resolution, m for x and y, rad for phi.
RANGE_RESOLUTION = {"length": 1e-5, "angle": 1e-4}


#: Reachable ranges: the scan's step (times the smallest radius for x and y;
#: rad for phi) and its extent (times the largest radius; rad for phi).
RANGE_STEP = {"length": 0.05, "angle": 0.02}
RANGE_EXTENT = {"length": 2.0, "angle": np.pi}


def _one_sample(hand, grasp, p_Bk, qs) -> tuple[str, str] | None:
    """(kind, why) of the first finger failing at poses p_Bk with postures qs, or None."""
    for j, f in enumerate(hand.fingers):
        rep = finger_report(f, grasp, j, p_Bk[None], np.atleast_2d(qs[j]))
        why = rep.failure(0)
        if why:
            return rep.limit_kind(0), f"finger {f.name}: {why}"
    return None


def reachable_limits(hand: Hand, grasp: Grasp, zeta, zeta_nominal, component: str, initial_error=None):
    """(lo, hi, why_lo, why_hi): how far zeta component `component` can move
    alone (the others held at zeta_nominal) from the grasp's nominal before a
    check of `check_workspace` fails, each way, and the limit met ('finger f1
    joint j2', 'finger f4 pad end', 'finger f2 singular', 'objects', or None
    when nothing fails within RANGE_EXTENT). A continuation along the line
    (steps of RANGE_STEP) finds the first failing step; bisection between it
    and the last good one narrows the bound to RANGE_RESOLUTION (the bound
    returned is the last good value, so a move to it passes the check).
    With an initial_error the motion starts there, as `check_workspace`'s."""
    zeta = tuple(zeta)
    c = zeta.index(component)
    radii = [o.radius for o in grasp.objects]
    kind = "angle" if component.endswith(".phi") else "length"
    step = RANGE_STEP[kind] * (min(radii) if kind == "length" else 1.0)
    extent = RANGE_EXTENT[kind] * (max(radii) if kind == "length" else 1.0)
    tol = RANGE_RESOLUTION[kind]
    z0 = np.asarray(zeta_nominal, float)
    t, p_path = motion_samples(grasp, zeta, z0, [], 0.0, 20, initial_error)  # the start, settled to zeta_nominal
    start = measure(hand, grasp, t, p_path)
    starts = [start_posture(f, grasp, j, p_path[0], f.q_nominal) for j, f in enumerate(hand.fingers)]
    p0, q_home = p_path[0], [q for q, _ in starts]
    bad0 = start.first_failure()
    if bad0 is not None:
        why = bad0[1].limit_kind(bad0[0])
        return 0.0, 0.0, why, why
    p_nom, q_nom = p_path[-1], [f.q[-1] for f in start.fingers]

    def advance(delta, p_prev, q_prev):
        """(p_B, qs, failure kind or None) at delta, continued from (p_prev, q_prev)."""
        z = z0.copy()
        z[c] += delta
        try:
            p = rolled_poses(grasp, zeta, z, p_prev, p0)
        except InputError:
            return None, None, "objects"
        qs = []
        for j, f in enumerate(hand.fingers):
            q = step_posture(f, grasp, j, starts[j][1], q_prev[j], p, q_home[j], p_prev)
            if q is None:
                return p, None, f"finger {f.name} out of reach"
            qs.append(q)
        bad = _one_sample(hand, grasp, p, qs)
        return p, qs, bad[0] if bad else None

    out = []
    for sign in (-1.0, 1.0):
        good, p, qs, why = 0.0, p_nom, q_nom, None
        while abs(good) < extent - 1e-12:
            trial = sign * min(abs(good) + step, extent)
            p1, qs1, why = advance(trial, p, qs)
            if why is None:
                good, p, qs = trial, p1, qs1
                continue
            bad = trial
            while abs(bad - good) > tol:
                mid = 0.5 * (good + bad)
                p1, qs1, w = advance(mid, p, qs)
                if w is None:
                    good, p, qs = mid, p1, qs1
                else:
                    bad, why = mid, w
            break
        out.append((good, why))
    (lo, why_lo), (hi, why_hi) = out
    return lo, hi, why_lo, why_hi


def reachable_range(
    hand: Hand, grasp: Grasp, zeta, zeta_nominal, component: str, initial_error=None
) -> tuple[float, float]:
    """(lo, hi): the offsets from zeta_nominal that zeta component `component`
    can take alone before a workspace check fails (`reachable_limits`)."""
    return reachable_limits(hand, grasp, zeta, zeta_nominal, component, initial_error)[:2]


def range_line(component: str, lo: float, hi: float, why_lo, why_hi) -> str:
    """'right.y: -0.0123 .. +0.0153 m (lower: finger f1 joint j2; upper: finger f4 pad end)'."""
    unit, fmt = ("rad", "+.4f") if component.endswith(".phi") else ("m", "+.4f")

    def limit(w):
        return w or "none within the search"

    return f"{component}: {lo:{fmt}} .. {hi:{fmt}} {unit} (lower: {limit(why_lo)}; upper: {limit(why_hi)})"
