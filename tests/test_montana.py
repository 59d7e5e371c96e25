"""Montana's contact kinematics (Appendix II, eqs. 31-34): forms of known
surfaces, hand-derived rolling cases, and the invariant that integrating the
equations alongside the rigid motion they come from keeps the two surfaces in
contact (same point, opposite normals, the integrated contact angle)."""

import numpy as np
import pytest

from rolldrake.analysis import montana as mt
from rolldrake.analysis.constraints import skew

# ---------------------------------------------------------------- forms


def test_sphere_forms():
    r, u = 0.3, np.array([0.7, 0.4])
    M, K, T = mt.Sphere(r).forms(u)
    np.testing.assert_allclose(M, np.diag([r * np.cos(u[1]), r]), atol=1e-14)
    np.testing.assert_allclose(K, np.eye(2) / r, atol=1e-12)
    np.testing.assert_allclose(T, [np.tan(u[1]) / r, 0.0], atol=1e-12)


def test_plane_and_cylinder_forms():
    M, K, T = mt.Plane().forms(np.array([0.2, -1.0]))
    np.testing.assert_allclose(M, np.eye(2))
    np.testing.assert_allclose(K, 0.0)
    np.testing.assert_allclose(T, 0.0)
    M, K, T = mt.Cylinder(0.05).forms(np.array([1.1, 0.3]))
    np.testing.assert_allclose(M, np.diag([0.05, 1.0]), atol=1e-15)
    np.testing.assert_allclose(K, np.diag([20.0, 0.0]), atol=1e-12)
    np.testing.assert_allclose(T, 0.0, atol=1e-12)


def test_ellipsoid_principal_curvatures_and_gauss_curvature():
    a, b, c = 0.3, 0.2, 0.1
    E = mt.Ellipsoid(a, b, c)
    np.testing.assert_allclose(E.curvature(np.zeros(2)), np.diag([a / b**2, a / c**2]), atol=1e-10)
    rng = np.random.default_rng(1)
    for _ in range(5):
        u = rng.uniform([-np.pi, -1.2], [np.pi, 1.2])
        K = E.curvature(u)
        np.testing.assert_allclose(K, K.T, atol=1e-9)  # the chart is not orthogonal, K still symmetric
        x, y, z = E.point(u)
        gauss = 1.0 / (a * b * c * (x**2 / a**4 + y**2 / b**4 + z**2 / c**4)) ** 2
        assert np.linalg.det(K) == pytest.approx(gauss, rel=1e-9)
        assert np.all(np.linalg.eigvalsh(K) > 0)  # convex


def test_curve_curvatures():
    assert mt.Circle(0.1).curvature(0.3) == pytest.approx(10.0)
    assert mt.Circle(0.1).metric(0.3) == pytest.approx(0.1)
    assert abs(mt.Line((-1.0, 0.0)).curvature(0.2)) < 1e-12  # a line's second derivative is zero: only round-off
    np.testing.assert_allclose(mt.Line((-1.0, 0.0)).tangent_normal(0.0)[1], [0.0, 1.0])
    a, b, u = 0.2, 0.1, 0.8
    assert mt.Ellipse(a, b).curvature(u) == pytest.approx(
        a * b / (a**2 * np.sin(u) ** 2 + b**2 * np.cos(u) ** 2) ** 1.5
    )
    np.testing.assert_allclose(mt.Circle(1.0).tangent_normal(0.5)[1], [np.cos(0.5), np.sin(0.5)])  # outward


def test_contact_angle_and_R_psi():
    R = mt.R_psi(0.4)
    np.testing.assert_allclose(R @ R, np.eye(2), atol=1e-15)
    fB = np.eye(3)
    fF = _finger_frame(fB, 0.4)
    assert mt.contact_angle(fB, fF) == pytest.approx(0.4)


# ---------------------------------------------------------------- hand-derived rolling


def test_disc_rolling_on_a_line_arc_lengths_equal():
    r, w = 0.1, 2.0
    disc, pad = mt.Circle(r), mt.Line((-1.0, 0.0))
    du_B, du_F = mt.planar_contact_rates(disc, pad, -np.pi / 2, 0.0, 0.0, w)
    assert du_B == pytest.approx(-w)  # the disc's contact point runs back by the rolled angle
    assert du_F == pytest.approx(r * w)  # and along the pad by the arc length
    t = np.linspace(0.0, 1.0, 11)
    uB, uF = mt.integrate_planar_contact(disc, pad, -np.pi / 2, 0.0, t, np.zeros(11), np.full(11, w))
    np.testing.assert_allclose(r * (uB[0] - uB), uF - uF[0], atol=1e-12)  # arc lengths equal
    np.testing.assert_allclose(uF, r * w * t, atol=1e-12)


def test_disc_rolling_on_a_disc():
    r1, r2, w = 0.1, 0.25, 1.5
    du_B, du_F = mt.planar_contact_rates(mt.Circle(r1), mt.Circle(r2), 0.0, np.pi, 0.0, w)
    assert du_B == pytest.approx(-w * r2 / (r1 + r2))
    assert r1 * abs(du_B) == pytest.approx(r2 * abs(du_F))
    # sliding without rotation: the point moves on each disc by v / (r1 + r2) of angle (same sense of travel)
    du_B, du_F = mt.planar_contact_rates(mt.Circle(r1), mt.Circle(r2), 0.0, np.pi, 0.3, 0.0)
    assert du_B == pytest.approx(-0.3 * (1 / r2) / (r1 * (1 / r1 + 1 / r2)))


def test_sphere_rolling_on_a_plane():
    r = 0.1
    # at the sphere's equator point (1, 0, 0): z_B = +x, frame x_B = +y, y_B = +z
    u_B, u_F = np.array([0.0, 0.0]), np.array([0.0, 0.0])
    du_B, du_F, dpsi = mt.rolling_rates(mt.Sphere(r), mt.Plane(), u_B, u_F, 0.0, np.array([0.0, 3.0, 0.0]))
    # rolling about y_B: the point moves on the sphere by -omega along x_B (arc r omega) and on the plane by r omega
    np.testing.assert_allclose(du_B, [-3.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(mt.Sphere(r).metric(u_B) @ du_B, [-0.3, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(du_F), 0.3, atol=1e-12)
    assert dpsi == pytest.approx(0.0)


# ---------------------------------------------------------------- invariant: the motion keeps the contact


def _finger_frame(frame_B, psi):
    """F's contact frame from B's: x_CF = cos psi x_B - sin psi y_B, z_CF = -z_B."""
    x, y, z = frame_B.T
    xF = np.cos(psi) * x - np.sin(psi) * y
    zF = -z
    return np.column_stack([xF, np.cross(zF, xF), zF])


def _initial_pose(B, F, u_B, u_F, psi):
    """B's pose (R, p) in F's frame putting f_B(u_B) on f_F(u_F) at contact angle psi."""
    fF = F.frame(u_F)
    xF, yF, zF = fF.T
    W = np.column_stack([np.cos(psi) * xF - np.sin(psi) * yF, -np.sin(psi) * xF - np.cos(psi) * yF, -zF])
    R = W @ B.frame(u_B).T
    return R, F.point(u_F) - R @ B.point(u_B)


def _contact_residual(B, F, R, p, u_B, u_F, psi):
    gap = np.linalg.norm(R @ B.point(u_B) + p - F.point(u_F))
    fB = R @ B.frame(u_B)
    normal = np.linalg.norm(fB[:, 2] + F.frame(u_F)[:, 2])
    angle = abs(np.angle(np.exp(1j * (mt.contact_angle(fB, F.frame(u_F)) - psi))))
    return gap, normal, angle


@pytest.mark.parametrize(
    "B, F, u_B, u_F, psi, sliding",
    [
        (mt.Sphere(0.1), mt.Plane(), [0.3, 0.2], [0.0, 0.0], 0.5, False),
        (mt.Sphere(0.1), mt.Plane(), [0.3, 0.2], [0.0, 0.0], 0.5, True),
        (mt.Ellipsoid(0.3, 0.2, 0.1), mt.Ellipsoid(0.15, 0.25, 0.2), [0.4, -0.3], [2.0, 0.2], 1.0, True),
        (mt.Ellipsoid(0.3, 0.2, 0.1), mt.Cylinder(0.2), [0.4, 0.3], [1.0, 0.0], -0.7, False),
        (mt.Cylinder(0.1), mt.Sphere(0.3), [0.2, 0.05], [0.1, 0.1], 2.0, True),  # object-object: both convex bodies
    ],
)
def test_integrated_contact_coordinates_stay_in_contact(B, F, u_B, u_F, psi, sliding):
    """Integrate B's rigid motion relative to F (F fixed) and eqs. 31-33
    together; the surfaces stay in contact with the integrated coordinates."""
    R, p = _initial_pose(B, F, np.array(u_B), np.array(u_F), psi)

    def twist(t):
        omega = np.array([0.8 * np.cos(2 * t), -0.6 + 0.3 * t, 0.5 if sliding else 0.0])
        v = np.array([0.05 * np.sin(3 * t), -0.04, 0.0]) if sliding else np.zeros(3)
        return v, omega

    def rate(t, y):
        R, p, uB, uF, ps = y[:9].reshape(3, 3), y[9:12], y[12:14], y[14:16], y[16]
        v, omega = twist(t)
        R_CB = R @ B.frame(uB)
        c = R @ B.point(uB) + p
        w_W = R_CB @ omega
        dp = R_CB @ v + np.cross(w_W, p - c)
        du_B, du_F, dpsi = mt.contact_rates(B, F, uB, uF, ps, v, omega)
        return np.r_[(skew(w_W) @ R).ravel(), dp, du_B, du_F, dpsi]

    y = mt.rk4(rate, np.r_[R.ravel(), p, u_B, u_F, psi], np.linspace(0.0, 1.0, 81))[-1]
    gap, normal, angle = _contact_residual(B, F, y[:9].reshape(3, 3), y[9:12], y[12:14], y[14:16], y[16])
    moved = np.linalg.norm(y[14:16] - np.array(u_F))
    assert moved > 0.05  # the contact did travel
    assert gap < 1e-6 and normal < 1e-5 and angle < 1e-5


def test_wrong_sign_breaks_the_contact():
    """The invariant test above detects an error: flip the sign of eq. 31's
    rotation term and the sphere leaves the plane."""
    B, F = mt.Sphere(0.1), mt.Plane()
    R, p = _initial_pose(B, F, np.array([0.3, 0.2]), np.zeros(2), 0.5)
    omega = np.array([0.8, -0.6, 0.0])

    def rate(t, y):
        R, p, uB, uF, ps = y[:9].reshape(3, 3), y[9:12], y[12:14], y[14:16], y[16]
        R_CB = R @ B.frame(uB)
        c = R @ B.point(uB) + p
        w_W = R_CB @ omega
        du_B, du_F, dpsi = mt.contact_rates(B, F, uB, uF, ps, np.zeros(3), -omega)
        return np.r_[(skew(w_W) @ R).ravel(), np.cross(w_W, p - c), du_B, du_F, dpsi]

    y = mt.rk4(rate, np.r_[R.ravel(), p, 0.3, 0.2, 0.0, 0.0, 0.5], np.linspace(0.0, 1.0, 101))[-1]
    assert _contact_residual(B, F, y[:9].reshape(3, 3), y[9:12], y[12:14], y[14:16], y[16])[0] > 1e-3


@pytest.mark.parametrize(
    "B, F",
    [
        (mt.Ellipse(0.2, 0.1), mt.Line((-1.0, 0.0))),
        (mt.Ellipse(0.2, 0.1), mt.Ellipse(0.1, 0.3)),
        (mt.Ellipse(0.1, 0.05), mt.Circle(0.4)),  # the validation's ellipse on its disc
        (mt.Circle(0.1), mt.Circle(0.1)),
        (mt.Circle(0.1), mt.Line((-1.0, 0.0))),
    ],
)
def test_planar_integration_stays_in_contact(B, F):
    """Planar: B's pose (x, y, phi) relative to fixed F and the planar eqs. 31-32
    integrated together (rolling with sliding) keep the curves touching. The
    circle cases hold the conventions the Fig. 6 contacts use (a disc's u is
    the angle from +x, a pad is Line((-1, 0)) with u_F = -x and outward
    normal +y), which the validation no longer checks with rows
    (docs/decisions/contact-kinematics-rows.md)."""
    uB0, uF0 = 0.3, 0.6
    tF, nF = F.tangent_normal(uF0)
    tB, nB = B.tangent_normal(uB0)
    phi = np.arctan2(-nF[1], -nF[0]) - np.arctan2(nB[1], nB[0])
    Rm = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    p = F.point(uF0) - Rm @ B.point(uB0)

    def rate(t, y):
        x, yy, ph, uB, uF = y
        Rm = np.array([[np.cos(ph), -np.sin(ph)], [np.sin(ph), np.cos(ph)]])
        c = Rm @ B.point(uB) + np.array([x, yy])
        tB = Rm @ B.tangent_normal(uB)[0]
        w, vx = 1.0 + np.sin(t), 0.05 * np.cos(2 * t)
        d = np.array([x, yy]) - c
        vo = vx * tB + w * np.array([-d[1], d[0]])
        du_B, du_F = mt.planar_contact_rates(B, F, uB, uF, vx, w)
        return np.array([vo[0], vo[1], w, du_B, du_F])

    y = mt.rk4(rate, [p[0], p[1], phi, uB0, uF0], np.linspace(0.0, 1.0, 81))[-1]
    ph = y[2]
    Rm = np.array([[np.cos(ph), -np.sin(ph)], [np.sin(ph), np.cos(ph)]])
    assert np.linalg.norm(Rm @ B.point(y[3]) + y[:2] - F.point(y[4])) < 1e-8
    assert np.linalg.norm(Rm @ B.tangent_normal(y[3])[1] + F.tangent_normal(y[4])[1]) < 1e-7
    assert abs(y[4] - uF0) > 0.05


def test_planar_equations_are_the_spatial_ones_in_the_plane():
    """A sphere rolling on a plane in a vertical plane is the disc on a line."""
    r, w, vx = 0.1, 2.0, 0.03
    # sphere point (0, -r, 0) (longitude -90 deg): frame x_B = +x, y_B = +z, z_B = -y
    du_B, du_F, _ = mt.contact_rates(
        mt.Sphere(r),
        mt.Plane(),
        np.array([-np.pi / 2, 0.0]),
        np.zeros(2),
        np.pi,
        np.array([vx, 0.0, 0.0]),
        np.array([0.0, w, 0.0]),
    )
    pB, pF = mt.planar_contact_rates(mt.Circle(r), mt.Line((-1.0, 0.0)), -np.pi / 2, 0.0, vx, w)
    assert du_B[0] == pytest.approx(pB)
    assert du_B[1] == pytest.approx(0.0)
    assert np.linalg.norm(du_F) == pytest.approx(abs(pF))


def test_relative_motion_of_rolling_bodies_is_pure_rolling():
    """Eq. 2 (D_Oit p_Bi = D_Olt p_Bl) means v = 0 and omega_z = 0 in the object-object case."""
    from rolldrake.analysis.constraints import contact_block

    rng = np.random.default_rng(3)
    n = np.array([0.0, 0.0, 1.0])
    r_i, r_l = -0.1 * n, 0.2 * n  # contact point relative to each centre; l above i... normal from l into i
    twist_l = rng.normal(size=6)
    D_i, D_l = contact_block(r_i, n), contact_block(r_l, n)
    # a twist of i with D_i p_i = D_l p_l: solve in the least-squares sense for one of them
    p_i = np.linalg.lstsq(D_i, D_l @ twist_l, rcond=None)[0]
    c = np.zeros(3)
    v, omega = mt.relative_motion(np.eye(3), c, (c - r_i, p_i[:3], p_i[3:]), (c - r_l, twist_l[:3], twist_l[3:]))
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    assert omega[2] == pytest.approx(0.0, abs=1e-12)
