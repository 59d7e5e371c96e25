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
(`rolldrake.analysis.analyze`); otherwise redrawn from the same stream.
"""

from __future__ import annotations

import numpy as np

from rolldrake.analysis import analyze
from rolldrake.analysis.grasp import grasp_from_dict

SEED = 20261221
SIZE = 40
#: least angle between two finger contacts on one disc, and from a finger contact to an object contact [deg]
MIN_SPACING, MIN_FROM_OBJECT = 35.0, 50.0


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


def grasp_set(size: int = SIZE, seed: int = SEED) -> list[tuple[str, dict, int]]:
    """[(name, grasp data, joints)] of the set: valid planar grasps (Conditions 1-3)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < size:
        index = len(out)
        data = _draw(rng, index)
        if data is None:
            continue
        data = _round_touching(data)
        try:
            rep = analyze(grasp_from_dict(data, source=f"set{index:02d}"))
        except Exception:  # noqa: BLE001 - a drawn grasp the loader refuses is redrawn
            continue
        if rep.condition_1 and rep.condition_2 and rep.condition_3:
            out.append((f"set{index:02d}", data, 2 if index % 2 == 0 else 3))
    return out


def set_grasp(name: str):
    """The Grasp and joints of one member of the set, by name."""
    for nm, data, joints in grasp_set():
        if nm == name:
            return grasp_from_dict(data, source=nm), joints
    raise KeyError(name)
