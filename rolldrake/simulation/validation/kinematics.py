"""The contact_kinematics topic: Montana's planar contact equations (eqs.
31-34) integrated from the simulated relative motion of a non-circular body
against the contact point, for an ellipse rocking on the ground and on a
fixed disc (`ellipse_rows`; the error budget of each row's tolerance in
`coordinate_row`), and the hydroelastic patches' centroids of the Fig. 6 run
(`centroid_offset_rows`). Also the velocity helpers the motion topic shares
(`finger_point_velocity`, `pad_depth`).

The Fig. 6 contacts (discs on pads, disc on disc) have no rows here: for
circles eqs. 31-32 reduce to u' = -w and the arc on the pad to the centre's
travel, so they checked sign conventions, which tests/test_montana.py checks
(docs/decisions/contact-kinematics-rows.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rolldrake.analysis import montana as mt
from rolldrake.simulation.systems.recorder import unpack
from rolldrake.simulation.validation.rows import Row, series_row
from rolldrake.simulation.validation.runs import ELLIPSE, ELLIPSE_DISC, EllipseScenario, Run, ellipse_run

#: Drake's time step in the ellipse runs [s]
TIME_STEP = EllipseScenario().time_step
#: how far Drake's point-contact point may lie from the geometric one along the support [m]
#: (the contact query's term of the budget for point contact; 0 for a geometric contact point,
#: which Newton's method finds to round-off): on the flat ground, where Drake's point is above the
#: ellipse's lowest point, the two differ by up to 0.11 mm (median 55 um; measured at 1 ms over
#: 0.5 s, the recorder one step late), uncorrelated with the rate - twice that
#: (tests/test_kinematics_rows.py holds it)
POINT_QUERY = 2e-4


def finger_point_velocity(g, hand, j, P):
    """Velocity of finger j's distal link at world point P and its angular rate."""
    a, b = hand.start[j], hand.start[j + 1]
    w = g.theta_dot[a:b]
    d = P - g.o[a:b]
    return np.array([-(w * d[:, 1]).sum(), (w * d[:, 0]).sum()]), float(w.sum())


def pad_depth(g, j, i, radius) -> float:
    """How deep disc i (of `radius`) is in finger j's pad: its radius minus the centre's distance from the pad."""
    normal = np.array([-g.pad_dir[j][1], g.pad_dir[j][0]])
    return radius - (g.p_B[3 * i : 3 * i + 2] - g.pad_origin[j]) @ normal


def _angle(v):
    return float(np.arctan2(v[1], v[0]))


def _first_stretch(idx: np.ndarray) -> np.ndarray:
    """The first unbroken run of consecutive sample indices."""
    return idx[: np.argmax(np.diff(np.r_[idx, -9]) != 1) + 1]


def _where(contact_model: str, drake: bool) -> str:
    """The row's contact_model text: the model and whose contact point is compared."""
    where = "Drake's contact point" if drake else "geometric contact point"
    return f"{contact_model}, {where}"


def centroid_offset_rows(r: Run, t_from: float) -> list[Row]:
    """Hydroelastic: how far each finger patch's centroid lies from the
    geometric contact point along the pad, against the patch's radius
    a = sqrt(2 r d - d^2) (d: the disc's depth in the pad)."""
    ts, log = r.ts, r.log
    rec = unpack(log["recorder"].T)
    t = log["t"]
    idx = np.flatnonzero((t >= t_from) & rec["present"][:, : ts.grasp.n].all(axis=1))
    rows = []
    for j, fc in enumerate(ts.grasp.finger_contacts):
        rad = ts.grasp.objects[fc.object].radius
        off, a = [], []
        for k in idx:
            g = ts.estimator.geometry(r.states[k])
            off.append((rec["point"][k, j, :2] - g.contact_W[j]) @ g.pad_dir[j])
            depth = pad_depth(g, j, fc.object, rad)
            a.append(np.sqrt(max(2 * rad * depth - depth**2, 0.0)))
        name = f"{ts.hand.fingers[j].name}-{ts.grasp.objects[fc.object].name}"
        rows.append(
            series_row(
                "contact_kinematics",
                f"{name}: patch centroid from the geometric contact point (< patch radius)",
                np.zeros(len(off)),
                off,
                tolerance=float(np.min(a)),
                unit="m",
                contact_model=f"{r.sc.plant.contact_model}, Drake's patch centroid",
                note="rolling resistance of the compliant patch; Montana's point is the patch's geometric centre",
            )
        )
    return rows


def _rot(ph: float) -> np.ndarray:
    return np.array([[np.cos(ph), -np.sin(ph)], [np.sin(ph), np.cos(ph)]])


def nearest_parameter(ell: mt.Ellipse, q, u0: float) -> float:
    """The parameter u of the ellipse's point nearest to q (body frame; Newton
    on (f(u) - q) . f'(u) = 0 from u0): for q inside, within the radius of
    curvature, the foot of the normal through q."""
    u = float(u0)
    for _ in range(30):
        f, d1, d2 = ell.derivatives(u)
        step = ((f - q) @ d1) / (d1 @ d1 + (f - q) @ d2)
        u -= step
        if abs(step) < 1e-13:
            break
    return u


def _normal_parameter(ell: mt.Ellipse, n_body) -> float:
    """The parameter whose outward normal (b cos u, a sin u) is along n_body."""
    return float(np.arctan2(ell.b * n_body[1], ell.a * n_body[0]))


@dataclass
class EllipseMotion:
    """One ellipse run's samples (the first unbroken stretch in contact):
    the contact coordinates measured (u_B on the ellipse, u_F on the
    support: -x on the ground, the angle about the disc centre on the disc),
    the relative motion at the geometric contact point (v_x along the
    ellipse's tangent, w), and the geometric depth of the rigid shapes."""

    support: str
    contact_model: str
    t: np.ndarray
    u_B: np.ndarray
    u_F: np.ndarray
    v_x: np.ndarray
    w: np.ndarray
    depth: np.ndarray


def ellipse_motion(t, X, rec, contact_model: str, support: str) -> EllipseMotion:
    """The contact coordinates from Drake's contact point (point contact: the
    ellipse's point nearest to it, and on the support) or the geometric one
    (hydroelastic: the ellipse's lowest point, or its point nearest to the
    disc centre), and the relative motion there."""
    a, b, _ = ELLIPSE
    ell = mt.Ellipse(a, b)
    C = np.array([0.0, -ELLIPSE_DISC])
    keep = _first_stretch(np.flatnonzero((t >= 0.02) & rec["present"][:, 0]))
    cols = {k: [] for k in ("u_B", "u_F", "v_x", "w", "depth")}
    u_prev = None
    for k in keep:
        x, y, ph, vxo, vyo, wo = X[k]
        p, Rm = np.array([x, y]), _rot(ph)
        if support == "ground":
            u_g = _normal_parameter(ell, Rm.T @ np.array([0.0, -1.0]))
            P = Rm @ ell.point(u_g) + p
            depth = -P[1]
        else:
            q = Rm.T @ (C - p)
            u_g = nearest_parameter(ell, q, _normal_parameter(ell, q) if u_prev is None else u_prev)
            P = Rm @ ell.point(u_g) + p
            depth = ELLIPSE_DISC - np.linalg.norm(P - C)
        u_prev = u_g
        c = rec["point"][k, 0, :2] if contact_model == "point" else P
        cols["u_B"].append(nearest_parameter(ell, Rm.T @ (c - p), u_g) if contact_model == "point" else u_g)
        cols["u_F"].append(-c[0] if support == "ground" else _angle(c - C))
        d = P - p
        cols["v_x"].append((np.array([vxo, vyo]) + wo * np.array([-d[1], d[0]])) @ (Rm @ ell.tangent_normal(u_g)[0]))
        cols["w"].append(wo)
        cols["depth"].append(depth)
    arr = {k: np.array(v) for k, v in cols.items()}
    arr["u_B"], arr["u_F"] = np.unwrap(arr["u_B"]), np.unwrap(arr["u_F"]) if support == "disc" else arr["u_F"]
    return EllipseMotion(support, contact_model, t[keep], **arr)


def support_curve(support: str, depth: float = 0.0) -> mt.Curve:
    """Montana's curve of the support, its surface moved `depth` into it (the
    surface the penetrating ellipse's deepest point touches): the ground is
    the same line, the disc a smaller circle about the same centre."""
    return mt.Line((-1.0, 0.0)) if support == "ground" else mt.Circle(ELLIPSE_DISC - depth)


def _scale(support: str) -> float:
    """From u_F to the arc on the support [m]."""
    return 1.0 if support == "ground" else ELLIPSE_DISC


def _budget(m: EllipseMotion, shape: mt.Curve, pred, half, which: int) -> tuple[dict, str]:
    """The error budget (terms, summed into the tolerance) of coordinate `which` (0: u_B [rad], 1: the arc on the
    support [m]) as the sum of its error terms, each from the run's relative
    motion and Montana's prediction (never from the measured coordinate):

    - time step: Drake moves the pose by h v_(n+1) (the velocity at the end
      of the step) where the integration of the samples is trapezoidal: they
      differ by h/2 (s'(t) - s'(0)), at most h/2 (max s' - min s'); point
      contact adds h max |s'|: the sampled contact results are those of the
      state one step earlier;
    - sampling: Montana integrated on every other sample against every
      sample (the difference over-estimates the error of the finer one, four
      times for a second-order interpolation);
    - penetration: the deepest points of shapes penetrating by d touch the
      support's surface moved d into it (`support_curve`; the ground's line is
      the same, the disc's circle smaller): integral of |s'(R) - s'(R - d_max)|
      along the prediction, d_max the largest geometric depth;
    - contact query (point contact): POINT_QUERY, over the ellipse's smallest
      metric b for u_B."""
    scale = 1.0 if which == 0 else _scale(m.support)
    s = scale * pred[which]
    rate = np.gradient(s, m.t)
    step = TIME_STEP / 2 * (rate.max() - rate.min())
    if m.contact_model == "point":
        step += TIME_STEP * np.abs(rate).max()
    sampling = float(np.max(np.abs(s[::2] - scale * half[which])))
    d_max = max(float(np.max(m.depth)), 0.0)
    F, F_in = support_curve(m.support), support_curve(m.support, d_max)
    diff = [
        abs(
            mt.planar_contact_rates(shape, F, uB, uF, vx, w)[which]
            - mt.planar_contact_rates(shape, F_in, uB, uF, vx, w)[which]
        )
        for uB, uF, vx, w in zip(pred[0], pred[1], m.v_x, m.w)
    ]
    penetration = scale * float(np.trapezoid(diff, m.t))
    query = POINT_QUERY / (ELLIPSE[1] if which == 0 else 1.0) if m.contact_model == "point" else 0.0
    terms = {"time step": step, "sampling": sampling, "penetration": penetration, "contact query": query}
    return terms, f"penetration from the largest geometric depth, {1e3 * d_max:.2g} mm"


def montana_prediction(m: EllipseMotion, shape: mt.Curve | None = None, every: int = 1):
    """Eqs. 31-32 (planar) for `shape` (default the run's ellipse) on the
    support, integrated from the measured start over every `every`-th sample
    of the relative motion. Returns (u_B, u_F) at those samples."""
    shape = shape if shape is not None else mt.Ellipse(*ELLIPSE[:2])
    sl = slice(None, None, every)
    return mt.integrate_planar_contact(shape, support_curve(m.support), m.u_B[0], m.u_F[0], m.t[sl], m.v_x[sl], m.w[sl])


def motion_rows(m: EllipseMotion, shape: mt.Curve | None = None) -> tuple[list[Row], tuple]:
    """The two rows of one ellipse run (the ellipse parameter u and the arc on
    the support, each from its first sample) and the arc's curve; `shape` is
    the curve Montana integrates (default the run's ellipse; a wrong one is
    a mutation the rows catch)."""
    shape = shape if shape is not None else mt.Ellipse(*ELLIPSE[:2])
    pred, half = montana_prediction(m, shape), montana_prediction(m, shape, every=2)
    model = _where(m.contact_model, m.contact_model == "point")
    on = f"ellipse on the {m.support}"
    rows = []
    for which, (name, unit) in enumerate(
        [
            ("ellipse parameter u", "rad"),
            ("travel along the ground" if m.support == "ground" else "arc on the disc", "m"),
        ]
    ):
        scale = 1.0 if which == 0 else _scale(m.support)
        meas = scale * ((m.u_B, m.u_F)[which] - (m.u_B, m.u_F)[which][0])
        p = scale * (pred[which] - pred[which][0])
        budget, note = _budget(m, shape, pred, half, which)
        rows.append(
            series_row(
                "contact_kinematics", f"{on}: {name}", p, meas, budget=budget, unit=unit, contact_model=model, note=note
            )
        )
        if which == 1:
            curve = (m.t, p, meas)
    return rows, curve


def ellipse_rows(contact_model: str, duration: float) -> tuple[list[Row], dict]:
    """The ellipse released at ELLIPSE_TILT rocks on the ground and on the
    fixed disc; Montana's planar eqs. (ellipse on a line, ellipse on a
    circle) integrated from its motion against the contact point (Drake's
    for point contact; for hydroelastic the geometric one: the ellipse's
    lowest point, its point nearest the disc centre, because the patch
    centroid shifts, see centroid_offset_rows) in the ellipse's parameter u
    (f = (a cos u, b sin u)) and along the support."""
    rows, curves = [], {}
    for support in ("ground", "disc"):
        t, X, rec = ellipse_run(contact_model, duration, support)
        r, curves[f"on the {support}"] = motion_rows(ellipse_motion(t, X, rec, contact_model, support))
        rows += r
    return rows, curves
