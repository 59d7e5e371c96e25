"""The Section X lift judged: its summary (`summarize_lift`: the discs' rise,
lift-off, rest, slip, the constancy of the torques and the verdicts), eq. 6
against the simulated velocities (`eq6_check`) and the verdict in one line
(`lift_verdict`). `ls` is a lift.LiftSystem, `sc` a lift_scenario.LiftScenario."""

import numpy as np

from rolldrake.analysis.grasp import Grasp, GraspError


def finger_contact_velocities(ls, log: dict, k: int) -> tuple[np.ndarray, Grasp]:
    """At log sample k: the velocity of each finger's distal link at its
    contact point (p_LF-dot, 2 n) and the grasp of that moment (objects where
    they are, made to touch exactly; finger contacts where the distal links'
    inner surfaces face the discs)."""
    from rolldrake.analysis.grasp import grasp_from_dict

    plant = ls.plant
    ctx = plant.CreateDefaultContext()
    x = np.zeros(plant.num_multibody_states())
    nq = plant.num_positions()
    for f, j in zip(ls.fingers, range(len(ls.fingers))):
        x[f.q] = log["q"][k, j * f.s : (j + 1) * f.s]
        x[nq + f.v] = log["v"][k, j * f.s : (j + 1) * f.s]
    for i, (_, jt) in enumerate(ls.discs):
        x[jt.position_start() : jt.position_start() + 3] = log["p_B"][k, i]
        x[nq + jt.velocity_start() : nq + jt.velocity_start() + 3] = log["v_B"][k, i]
    plant.SetPositionsAndVelocities(ctx, x)
    p = log["p_B"][k, :, :2].copy()
    R = [o.radius for o in ls.grasp.objects]
    mid = (p[0] * R[1] + p[1] * R[0]) / (R[0] + R[1])
    d = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
    p[0], p[1] = mid - R[0] * d, mid + R[1] * d  # touching exactly (SAP presses them in by micrometres)
    pdot, contacts = [], []
    for j, fc in enumerate(ls.grasp.finger_contacts):
        body = ls.links[j][-1]
        X = plant.EvalBodyPoseInWorld(ctx, body)
        V = plant.EvalBodySpatialVelocityInWorld(ctx, body)
        inner = ls.poses[j].side * X.rotation().matrix()[:2, 1]  # the inner surface's normal, towards the disc
        i = fc.object
        P = p[i] - R[i] * inner
        P3 = np.r_[P, 0.0]
        pdot.append((V.translational() + np.cross(V.rotational(), P3 - X.translation()))[:2])
        contacts.append(
            {
                "finger": fc.finger,
                "object": ls.grasp.objects[i].name,
                "angle_deg": float(np.degrees(np.arctan2(-inner[1], -inner[0]))),
            }
        )
    g = grasp_from_dict(
        {
            "dimension": 2,
            "friction": ls.grasp.finger_contacts[0].friction,
            "objects": [
                {"name": o.name, "radius": o.radius, "mass": o.mass, "position": p[i].tolist()}
                for i, o in enumerate(ls.grasp.objects)
            ],
            "finger_contacts": contacts,
            "object_contacts": [[ls.grasp.objects[0].name, ls.grasp.objects[1].name]],
        },
        source=f"<lift at t = {log['t'][k]:.3f} s>",
    )
    return np.concatenate(pdot), g


def eq6_check(ls, sc, log: dict) -> dict | None:
    """Eq. 6 with the simulated finger contact velocities at velocity_check_time
    against the simulated object velocities, and the ideal horizontal push of
    the starting grasp (analysis.lift.horizontal_push) scaled to the same
    inward speed."""
    from rolldrake.analysis.lift import eq6_object_velocities, horizontal_push

    t = log["t"]
    if not len(t) or t[-1] < sc.velocity_check_time:
        return None
    k = int(np.searchsorted(t, sc.velocity_check_time))
    pdot_LF, g = finger_contact_velocities(ls, log, k)
    pred = eq6_object_velocities(g, pdot_LF)
    sim = log["v_B"][k]
    push = horizontal_push(ls.grasp)
    inward = np.mean([abs(pdot_LF[0]), abs(pdot_LF[2])])
    ideal = push.pdot_B * inward / push.speed
    scale = np.abs(sim).max(axis=0)
    return {
        "t": float(t[k]),
        "finger_contact_velocity": pdot_LF.reshape(-1, 2).tolist(),
        "simulated": sim.tolist(),
        "eq6_from_simulated_fingers": pred.tolist(),
        "eq6_horizontal_push": ideal.tolist(),
        "relative_error": float(np.abs(pred - sim).max() / max(np.abs(sim).max(), 1e-12)),
        "relative_error_xy_phi": (np.abs(pred - sim).max(axis=0) / np.maximum(scale, 1e-12)).tolist(),
        "vy_ratio_sim_over_push": [
            float(sim[i, 1] / ideal[i, 1]) if abs(ideal[i, 1]) > 1e-12 else None for i in range(len(sim))
        ],
    }


def summarize_lift(ls, sc, log: dict, failure: str | None, wall: float) -> dict:
    """Rise of each disc (m and radii), lift-off time, final speeds, max slip,
    rolling directions, constancy of the torques, and the verdicts."""
    t, p, v = log["t"], log["p_B"], log["v_B"]
    objs = [o.name for o in ls.grasp.objects]
    R = np.array([o.radius for o in ls.grasp.objects])
    n = len(t)
    out = {
        "contact_model": sc.plant.contact_model,
        "alpha_deg": ls.alpha_deg,
        "friction": ls.grasp.finger_contacts[0].friction,
        "torques": ls.tau.tolist(),
        "lift_threshold": sc.lift_threshold,
        "t_end": float(t[-1]) if n else 0.0,
        "failure": failure,
        "wall_time": wall,
        "interrupted": bool(failure and failure.startswith("interrupted")),
    }
    if n < 2:
        return out | {"lifted": False, "equilibrium": False}
    rise = p[-1, :, 1] - p[0, :, 1]
    dphi = p[-1, :, 2] - p[0, :, 2]
    table = log["table_force"]
    on = (table > 1e-6).any(axis=1)
    lift_off = None
    if not on[-1]:
        last_on = np.flatnonzero(on)
        lift_off = float(t[last_on[-1] + 1]) if len(last_on) else float(t[0])
    speed = np.maximum(np.linalg.norm(v[:, :, :2], axis=2), np.abs(v[:, :, 2]) * R)  # centre or rim, the larger
    window = t >= t[-1] - sc.rest_window
    rest = speed[window].max(axis=0)
    names = list(log["contact_names"])
    grip = [k for k, nm in enumerate(names) if not nm.startswith("table-")]
    slip = np.nan_to_num(log["slip_speed"][1:, grip])
    tau = log["tau"]
    off_table = bool(not on[window].any())
    lifted = bool(np.all(rise >= sc.lift_threshold * R))
    at_rest = bool(np.all(rest < sc.rest_speed))
    fn_end = log["f_normal"][-1]
    out.update(
        {
            "rise": dict(zip(objs, map(float, rise))),
            "rise_in_radii": dict(zip(objs, map(float, rise / R))),
            "rotation": dict(zip(objs, map(float, dphi))),
            "rolled_opposite": bool(dphi[0] * dphi[1] < 0 and min(abs(dphi)) > 1e-3),
            "lift_off_time": lift_off,
            "final_speed": dict(zip(objs, map(float, speed[-1]))),
            "max_speed_last_window": dict(zip(objs, map(float, rest))),
            "max_slip_speed": float(slip.max()) if slip.size else None,
            "max_slip_speed_per_contact": {names[k]: float(slip[:, c].max()) for c, k in enumerate(grip)},
            "torque_max_change": float(np.abs(tau - tau[0]).max()),
            "final_contacts": {nm: float(f) for nm, f in zip(names, fn_end) if f > 1e-6},
            "lifted": lifted and failure is None,
            "off_table": off_table,
            "at_rest": at_rest,
            "equilibrium": bool(lifted and off_table and at_rest and failure is None),
        }
    )
    try:
        out["eq6_check"] = eq6_check(ls, sc, log)
    except (GraspError, np.linalg.LinAlgError, ValueError) as e:  # the discs already apart, or L singular
        out["eq6_check"] = {"error": str(e)}
    return out


def lift_verdict(summary: dict) -> str | None:
    """None when the lift did what Section X says, else why not (one line)."""
    if summary.get("failure"):
        return summary["failure"]
    why = []
    if not summary.get("lifted"):
        rr = summary.get("rise_in_radii", {})
        why.append("not lifted (rise " + ", ".join(f"{k} {v:.2f} R" for k, v in rr.items()) + ")")
    if not summary.get("off_table", False):
        why.append("still on the table")
    if not summary.get("at_rest", False):
        sp = summary.get("max_speed_last_window", {})
        why.append("not at rest (" + ", ".join(f"{k} {v * 1e3:.2f} mm/s" for k, v in sp.items()) + ")")
    return "; ".join(why) or None
