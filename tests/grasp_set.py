"""The hand-design set: seeded random valid planar grasps (scripts/hand_set.py
designs a hand for each and tracks every zeta component +-2 mm / +-20 mrad;
tests/test_hand_design.py checks a few of them).

Each grasp: 1 to 4 discs in a touching tree (radii from r_min to 3 r_min,
r_min 2 to 6 cm; masses 50 g to 1 kg), 2 to 9 finger contacts (at least one
per disc), every contact at least 35 deg from the others on its disc and 50
deg from where its disc touches another (a pad there would be inside the
other disc), friction 0.5 to 0.9; every other grasp has a pair of contacts
exactly 35 deg apart on one disc; 2 joints for even indices, 3 for odd.
Kept only when the analysis says Conditions 1, 2 and 3 hold
(`rolldrake.analysis.analyze`), Condition 3 also with the friction the
run's squeeze allows itself (`InternalForce.friction_margin` x mu: its QP
keeps every contact inside that cone, and finds no internal force when
only the full cone holds the objects), and the motion asked of it exists: each zeta
component at +-ENVELOPE with the others held, the discs can be placed
touching (`initial.object_poses`; a zeta component that is the x of a disc
resting almost level against another cannot move 2 mm). Otherwise redrawn
from the same stream (`grasp_set(..., rejected=[])` collects the reasons).
"""

from __future__ import annotations

import numpy as np

from rolldrake.analysis import analyze
from rolldrake.analysis.grasp import grasp_from_dict
from rolldrake.inputs.errors import InputError
from rolldrake.simulation.plant.initial import object_poses
from rolldrake.simulation.scenario import InternalForce

SEED = 20261221
SIZE = 40
#: least angle between two finger contacts on one disc, and from a finger contact to an object contact [deg]
MIN_SPACING, MIN_FROM_OBJECT = 35.0, 50.0
#: the motion of the set: every zeta component by +- these (m for x and y, rad for phi)
ENVELOPE = {"position": 0.002, "angle": 0.02}


def _angle_gap(a, b) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def _discs(rng, m):
    r_min = float(rng.uniform(0.02, 0.06))
    radii, centres, contacts = [], [], []
    for i in range(m):
        r = r_min if i == 0 else float(r_min * rng.uniform(1.0, 3.0))
        for _ in range(200):
            if i == 0:
                c, parent = np.zeros(2), None
                break
            parent = int(rng.integers(i))
            a = rng.uniform(0, 2 * np.pi)
            c = centres[parent] + (radii[parent] + r) * np.array([np.cos(a), np.sin(a)])
            if all(np.linalg.norm(c - centres[k]) > radii[k] + r + 0.2 * r_min for k in range(i) if k != parent):
                break
        else:
            return None
        radii.append(r)
        centres.append(c)
        if parent is not None:
            contacts.append((parent, i))
    return radii, centres, contacts


def _draw(rng, index: int):
    m = int(rng.integers(1, 5))
    placed = _discs(rng, m)
    if placed is None:
        return None
    radii, centres, contacts = placed
    blocked = {i: [] for i in range(m)}  # directions [deg] of the object contacts on each disc
    for a, b in contacts:
        d = centres[b] - centres[a]
        blocked[a].append(np.degrees(np.arctan2(d[1], d[0])))
        blocked[b].append(np.degrees(np.arctan2(-d[1], -d[0])))
    n = int(rng.integers(max(2, m), 10))
    owners = list(range(m)) + [int(x) for x in rng.integers(0, m, n - m)]
    angles: dict[int, list[float]] = {i: [] for i in range(m)}
    close_pair = index % 2 == 1
    for i in owners:
        for _ in range(200):
            if close_pair and angles[i]:  # exactly 35 deg from the disc's first contact
                a = angles[i][0] + MIN_SPACING * (1 if rng.uniform() < 0.5 else -1)
                close_pair = False
            else:
                a = float(rng.uniform(-180.0, 180.0))
            a = (a + 180.0) % 360.0 - 180.0
            if all(_angle_gap(a, b) >= MIN_SPACING - 1e-9 for b in angles[i]) and all(
                _angle_gap(a, b) >= MIN_FROM_OBJECT for b in blocked[i]
            ):
                angles[i].append(float(a))
                break
        else:
            return None
    fingers = [
        {"finger": f"f{k + 1}", "object": f"B{i + 1}", "angle_deg": round(a, 3)}
        for k, (i, a) in enumerate((i, a) for i in range(m) for a in angles[i])
    ]
    return {
        "dimension": 2,
        "friction": round(float(rng.uniform(0.5, 0.9)), 3),
        "objects": [
            {
                "name": f"B{i + 1}",
                "radius": round(radii[i], 5),
                "mass": round(float(rng.uniform(0.05, 1.0)), 3),
                "position": [round(float(x), 6) for x in centres[i]],
            }
            for i in range(m)
        ],
        "finger_contacts": fingers,
        "object_contacts": [[f"B{a + 1}", f"B{b + 1}"] for a, b in contacts],
    }


def _round_touching(data):
    """Rounded positions keep the discs touching: rebuild each child's centre from its parent's."""
    objs = {o["name"]: o for o in data["objects"]}
    for a, b in data["object_contacts"]:
        pa, pb = np.array(objs[a]["position"]), np.array(objs[b]["position"])
        d = pb - pa
        objs[b]["position"] = (pa + (objs[a]["radius"] + objs[b]["radius"]) * d / np.linalg.norm(d)).tolist()
    return data


def _movable(grasp, rep) -> bool:
    """Every zeta component can be moved by +-ENVELOPE with the discs touching."""
    zeta = rep.motion.zeta
    z0 = rep.motion.E_B @ np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    for c, name in enumerate(zeta):
        for sign in (1.0, -1.0):
            target = z0.copy()
            target[c] += sign * ENVELOPE["angle" if name.endswith(".phi") else "position"]
            try:
                object_poses(grasp, zeta, target)
            except InputError:
                return False
    return True


def grasp_set(size: int = SIZE, seed: int = SEED, rejected: list | None = None) -> list[tuple[str, dict, int]]:
    """[(name, grasp data, joints)] of the set: valid planar grasps (Conditions 1-3) whose motion exists."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < size:
        index = len(out)
        data = _draw(rng, index)
        if data is None:
            continue
        data = _round_touching(data)
        try:
            grasp = grasp_from_dict(data, source=f"set{index:02d}")
            rep = analyze(grasp)
        except InputError as e:  # a drawn grasp the loader refuses is redrawn
            why = str(e)
        else:
            tight = dict(data, friction=data["friction"] * InternalForce().friction_margin)
            if not (rep.condition_1 and rep.condition_2 and rep.condition_3):
                why = "a condition fails"
            elif not analyze(grasp_from_dict(tight, source="<margin>")).condition_3:
                why = "Condition 3 fails with the squeeze's friction margin"
            elif not _movable(grasp, rep):
                why = "the envelope cannot be reached"
            else:
                out.append((f"set{index:02d}", data, 2 if index % 2 == 0 else 3))
                continue
        if rejected is not None:
            rejected.append(why)
    return out


def set_grasp(name: str):
    """The Grasp and joints of one member of the set, by name."""
    for nm, data, joints in grasp_set(int(name.removeprefix("set")) + 1):  # the stream's first ones are the same
        if nm == name:
            return grasp_from_dict(data, source=nm), joints
    raise KeyError(name)
