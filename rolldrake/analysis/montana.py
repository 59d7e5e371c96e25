"""Montana's contact kinematics (Appendix II, eqs. 31-34) for parameterised
surfaces and curves.

A surface is f(u) in R^3, u in R^2, with the outward normal f_u1 x f_u2. Its
normalized Gauss frame is x = f_u1/|f_u1|, z = the unit normal, y = z x x,
and its forms, for any chart (orthogonal or not, docs/decisions/montana-forms.md), are

    M = [x y]^T [f_u1 f_u2]                   metric (2x2; diag(|f_u1|, |f_u2|) orthogonal)
    K = [x y]^T [z_u1 z_u2] M^-1              curvature form (symmetric; 1/r I for a sphere)
    T = y^T [x_u1 x_u2] M^-1                  torsion (connection) form (1x2)

Contact of object B (Montana's object 1) and finger F (object 2; or another
object, the object-object case): (v, omega) is the velocity of B's contact
frame relative to F's, written in B's contact frame; psi the contact angle
(rotating x_CB by -psi about z_CB gives x_CF). Then eqs. 31-34:

    u_B' = M_B^-1 (K_B + K~_F)^-1 ([-w_y, w_x] - K~_F [v_x, v_y])         (31)
    u_F' = M_F^-1 R_psi (K_B + K~_F)^-1 ([-w_y, w_x] + K_B [v_x, v_y])    (32)
    psi' = w_z + T_B M_B u_B' + T_F M_F u_F'                             (33)
    v_z = 0                                                              (34)

with R_psi = [[cos, -sin], [-sin, -cos]] and K~_F = R_psi K_F R_psi. Pure
rolling: v_x = v_y = w_z = 0.

A planar curve is f(u) in R^2 traversed counter-clockwise around its body,
outward normal n = (t_y, -t_x); metric |f'|, curvature (f' x f'')/|f'|^3. In
the plane psi = pi always, and eqs. 31-32 become (v_x along t_B, w about +z)

    u_B' = (-w - k_F v_x) / (M_B (k_B + k_F)),   u_F' = (w - k_B v_x) / (M_F (k_B + k_F)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# ---------------------------------------------------------------- surfaces


class Surface:
    """A parameterised surface; subclasses give f and its first and second derivatives."""

    def derivatives(self, u) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """f (3), f_u = [f_u1 f_u2] (3x2), f_11, f_12, f_22 (3 each)."""
        raise NotImplementedError

    def point(self, u) -> np.ndarray:
        return self.derivatives(u)[0]

    def frame(self, u) -> np.ndarray:
        """The normalized Gauss frame [x y z] (3x3, columns), z the outward normal."""
        _, F, *_ = self.derivatives(u)
        x = F[:, 0] / np.linalg.norm(F[:, 0])
        n = np.cross(F[:, 0], F[:, 1])
        z = n / np.linalg.norm(n)
        return np.column_stack([x, np.cross(z, x), z])

    def forms(self, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, K, T): metric, curvature form and torsion form at u."""
        _, F, f11, f12, f22 = self.derivatives(u)
        a, b = F[:, 0], F[:, 1]
        la = np.linalg.norm(a)
        x = a / la
        n = np.cross(a, b)
        ln = np.linalg.norm(n)
        z = n / ln
        y = np.cross(z, x)
        second = ((f11, f12), (f12, f22))  # d(f_u1)/du_k, d(f_u2)/du_k
        dx, dz = [], []
        for k in range(2):
            da, db = second[0][k], second[1][k]
            dx.append((da - x * (x @ da)) / la)
            dn = np.cross(da, b) + np.cross(a, db)
            dz.append((dn - z * (z @ dn)) / ln)
        M = np.array([[x @ a, x @ b], [y @ a, y @ b]])
        Minv = np.linalg.inv(M)
        Z = np.column_stack(dz)
        K = np.array([x @ Z, y @ Z]) @ Minv
        T = (y @ np.column_stack(dx)) @ Minv
        return M, K, T

    def metric(self, u) -> np.ndarray:
        return self.forms(u)[0]

    def curvature(self, u) -> np.ndarray:
        return self.forms(u)[1]

    def torsion(self, u) -> np.ndarray:
        return self.forms(u)[2]


@dataclass(frozen=True)
class Sphere(Surface):
    """r (cos u1 cos u2, sin u1 cos u2, sin u2): longitude u1, latitude u2."""

    radius: float

    def derivatives(self, u):
        return Ellipsoid(self.radius, self.radius, self.radius).derivatives(u)


@dataclass(frozen=True)
class Ellipsoid(Surface):
    """(a cos u1 cos u2, b sin u1 cos u2, c sin u2) (not an orthogonal chart unless a = b)."""

    a: float
    b: float
    c: float

    def derivatives(self, u):
        s = np.array([self.a, self.b, self.c])
        c1, s1, c2, s2 = np.cos(u[0]), np.sin(u[0]), np.cos(u[1]), np.sin(u[1])
        f = s * np.array([c1 * c2, s1 * c2, s2])
        f1 = s * np.array([-s1 * c2, c1 * c2, 0.0])
        f2 = s * np.array([-c1 * s2, -s1 * s2, c2])
        f11 = s * np.array([-c1 * c2, -s1 * c2, 0.0])
        f12 = s * np.array([s1 * s2, -c1 * s2, 0.0])
        f22 = s * np.array([-c1 * c2, -s1 * c2, -s2])
        return f, np.column_stack([f1, f2]), f11, f12, f22


@dataclass(frozen=True)
class Plane(Surface):
    """(u1, u2, 0), outward normal +z."""

    def derivatives(self, u):
        z = np.zeros(3)
        return np.array([u[0], u[1], 0.0]), np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), z, z, z


@dataclass(frozen=True)
class Cylinder(Surface):
    """(r cos u1, r sin u1, u2), axis z, outward normal radial."""

    radius: float

    def derivatives(self, u):
        r, c, s = self.radius, np.cos(u[0]), np.sin(u[0])
        z = np.zeros(3)
        return (
            np.array([r * c, r * s, u[1]]),
            np.array([[-r * s, 0.0], [r * c, 0.0], [0.0, 1.0]]),
            np.array([-r * c, -r * s, 0.0]),
            z,
            z,
        )


def R_psi(psi: float) -> np.ndarray:
    """R_psi of Appendix II: [[cos, -sin], [-sin, -cos]] (its own inverse)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s], [-s, -c]])


def contact_angle(frame_B: np.ndarray, frame_F: np.ndarray) -> float:
    """psi: the angle by which x_CB is rotated about z_CB (by -psi) onto x_CF."""
    xF = frame_F[:, 0]
    return float(np.arctan2(-(xF @ frame_B[:, 1]), xF @ frame_B[:, 0]))


def contact_rates(B: Surface, F: Surface, u_B, u_F, psi: float, v, omega) -> tuple[np.ndarray, np.ndarray, float]:
    """Eqs. 31-33: (u_B', u_F', psi') for the velocity (v, omega) of B's contact
    frame relative to F's, in B's contact frame (v[2] is eq. 34's v_z, assumed 0)."""
    M_B, K_B, T_B = B.forms(u_B)
    M_F, K_F, T_F = F.forms(u_F)
    R = R_psi(psi)
    Kt_F = R @ K_F @ R
    rel = np.linalg.inv(K_B + Kt_F)
    w = np.array([-omega[1], omega[0]])
    vt = np.asarray(v[:2], float)
    du_B = np.linalg.solve(M_B, rel @ (w - Kt_F @ vt))  # (31)
    du_F = np.linalg.solve(M_F, R @ rel @ (w + K_B @ vt))  # (32)
    dpsi = omega[2] + T_B @ M_B @ du_B + T_F @ M_F @ du_F  # (33)
    return du_B, du_F, float(dpsi)


def rolling_rates(B: Surface, F: Surface, u_B, u_F, psi: float, omega) -> tuple[np.ndarray, np.ndarray, float]:
    """Pure rolling (v_x = v_y = w_z = 0) in eqs. 31-33."""
    return contact_rates(B, F, u_B, u_F, psi, np.zeros(3), np.array([omega[0], omega[1], 0.0]))


def contact_point_velocity(B: Surface, u_B, du_B) -> np.ndarray:
    """^Bi p_C-dot = df_Bi/du^T u_B' (end of Appendix II), in B's own frame."""
    return B.derivatives(u_B)[1] @ du_B


def relative_motion(R_CB: np.ndarray, c: np.ndarray, body_B, body_F) -> tuple[np.ndarray, np.ndarray]:
    """(v, omega) of B's contact frame relative to F's, in B's contact frame.
    R_CB: B's contact frame in the world (3x3), c: the contact point; body_X =
    (origin p, velocity of the origin, angular velocity), all in the world.
    For the object-object case pass the second object as body_F."""
    pB, vB, wB = (np.asarray(a, float) for a in body_B)
    pF, vF, wF = (np.asarray(a, float) for a in body_F)
    dv = (vB + np.cross(wB, c - pB)) - (vF + np.cross(wF, c - pF))
    return R_CB.T @ dv, R_CB.T @ (wB - wF)


# ---------------------------------------------------------------- planar curves


class Curve:
    """A planar curve, counter-clockwise around its body; subclasses give f, f', f''."""

    def derivatives(self, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def point(self, u) -> np.ndarray:
        return self.derivatives(u)[0]

    def tangent_normal(self, u) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent t and outward normal n = (t_y, -t_x)."""
        d = self.derivatives(u)[1]
        t = d / np.linalg.norm(d)
        return t, np.array([t[1], -t[0]])

    def metric(self, u) -> float:
        return float(np.linalg.norm(self.derivatives(u)[1]))

    def curvature(self, u) -> float:
        _, d1, d2 = self.derivatives(u)
        return float((d1[0] * d2[1] - d1[1] * d2[0]) / np.linalg.norm(d1) ** 3)


@dataclass(frozen=True)
class Circle(Curve):
    """r (cos u, sin u): u is the angle from +x."""

    radius: float

    def derivatives(self, u):
        c, s = np.cos(u), np.sin(u)
        r = self.radius
        return r * np.array([c, s]), r * np.array([-s, c]), r * np.array([-c, -s])


@dataclass(frozen=True)
class Ellipse(Curve):
    """(a cos u, b sin u)."""

    a: float
    b: float

    def derivatives(self, u):
        c, s = np.cos(u), np.sin(u)
        return (
            np.array([self.a * c, self.b * s]),
            np.array([-self.a * s, self.b * c]),
            np.array([-self.a * c, -self.b * s]),
        )


@dataclass(frozen=True)
class Line(Curve):
    """origin + u direction; the body lies to the left of `direction`, the
    outward normal to its right: direction (-1, 0) is a pad along x with
    outward normal +y and u = -x."""

    direction: tuple[float, float] = (1.0, 0.0)
    origin: tuple[float, float] = (0.0, 0.0)

    def derivatives(self, u):
        d = np.asarray(self.direction, float) / np.linalg.norm(self.direction)
        return np.asarray(self.origin, float) + u * d, d, np.zeros(2)


def planar_contact_rates(B: Curve, F: Curve, u_B: float, u_F: float, v_x: float, omega: float) -> tuple[float, float]:
    """Eqs. 31-32 in the plane (psi = pi): (u_B', u_F') for the velocity of B
    relative to F: v_x along B's tangent at the contact, omega about +z."""
    kB, kF = B.curvature(u_B), F.curvature(u_F)
    rel = kB + kF
    return (-omega - kF * v_x) / (B.metric(u_B) * rel), (omega - kB * v_x) / (F.metric(u_F) * rel)


def planar_relative_motion(
    t_B: np.ndarray, n_B: np.ndarray, c: np.ndarray, body_B, body_F
) -> tuple[float, float, float]:
    """(v_x, v_z, omega) of B relative to F at contact point c: along B's
    tangent t_B, along its normal n_B (eq. 34 says 0), and the angular rate.
    body_X = (origin (2), origin velocity (2), angular rate)."""
    pB, vB, wB = body_B
    pF, vF, wF = body_F

    def vel(p, v, w):
        d = np.asarray(c, float) - np.asarray(p, float)
        return np.asarray(v, float) + w * np.array([-d[1], d[0]])

    dv = vel(pB, vB, wB) - vel(pF, vF, wF)
    return float(dv @ t_B), float(dv @ n_B), float(wB - wF)


# ---------------------------------------------------------------- integration


def rk4(rate, y0, times, substeps: int = 1) -> np.ndarray:
    """Integrate y' = rate(t, y) with classical Runge-Kutta over the time grid
    (each interval split in `substeps`); returns y at every time (rows)."""
    y = np.array(y0, float)
    out = [y.copy()]
    for ta, tb in zip(times[:-1], times[1:]):
        h = (tb - ta) / substeps
        for k in range(substeps):
            t = ta + k * h
            k1 = rate(t, y)
            k2 = rate(t + h / 2, y + h / 2 * k1)
            k3 = rate(t + h / 2, y + h / 2 * k2)
            k4 = rate(t + h, y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(y.copy())
    return np.array(out)


def _interp(times, values):
    times, values = np.asarray(times, float), np.asarray(values, float)

    def at(t):
        return np.array([np.interp(t, times, values[:, k]) for k in range(values.shape[1])])

    return at


def integrate_contact(B: Surface, F: Surface, u_B0, u_F0, psi0: float, times, v, omega, substeps: int = 4):
    """Integrate eqs. 31-33 over `times` for the relative velocity samples
    v, omega (rows per time, B's contact frame; linear in between).
    Returns (u_B (N x 2), u_F (N x 2), psi (N))."""
    vf, wf = _interp(times, v), _interp(times, omega)

    def rate(t, y):
        du_B, du_F, dpsi = contact_rates(B, F, y[:2], y[2:4], y[4], vf(t), wf(t))
        return np.r_[du_B, du_F, dpsi]

    y = rk4(rate, np.r_[u_B0, u_F0, psi0], np.asarray(times, float), substeps)
    return y[:, :2], y[:, 2:4], y[:, 4]


def integrate_planar_contact(B: Curve, F: Curve, u_B0: float, u_F0: float, times, v_x, omega, substeps: int = 4):
    """Integrate the planar eqs. 31-32 over `times` for samples of v_x and
    omega (linear in between). Returns (u_B (N), u_F (N))."""
    times = np.asarray(times, float)
    vf = _interp(times, np.c_[v_x, omega])

    def rate(t, y):
        vx, w = vf(t)
        return np.array(planar_contact_rates(B, F, y[0], y[1], vx, w))

    y = rk4(rate, [u_B0, u_F0], times, substeps)
    return y[:, 0], y[:, 1]
