"""The contact_kinematics rows of the rocking ellipse (on the ground and on
the fixed disc, point contact): they pass, they test the ellipse's geometry
(a wrong semi-axis in the Montana integration fails them), and their
tolerance is an error budget that does not follow the measured coordinate."""

from dataclasses import replace

import numpy as np
import pytest

from rolldrake.analysis import montana as mt
from rolldrake.simulation.validation import kinematics as K


@pytest.fixture(scope="module", params=["ground", "disc"])
def motion(request):
    t, X, rec = K.ellipse_run("point", 0.6, request.param)
    return K.ellipse_motion(t, X, rec, "point", request.param)


def test_ellipse_rows_pass_and_the_contact_travels(motion):
    rows, (t, pred, meas) = K.motion_rows(motion)
    assert len(rows) == 2 and all(r.passed for r in rows), [(r.name, r.error, r.tolerance) for r in rows]
    u_row, arc_row = rows
    assert abs(u_row.measured) > 0.5  # the contact runs over a good part of the ellipse [rad]
    assert abs(arc_row.measured) > 0.02  # and centimetres along the support [m]
    # the budget is a fraction of what it bounds: the rows are not vacuous
    assert u_row.tolerance < 0.05 * abs(u_row.measured) and arc_row.tolerance < 0.05 * abs(arc_row.measured)


@pytest.mark.parametrize("shape", [mt.Ellipse(0.1, 0.055), mt.Ellipse(0.11, 0.05)])
def test_a_wrong_semi_axis_in_the_integration_fails_the_rows(motion, shape):
    """Mutation: Montana integrated for an ellipse 10 % off in one semi-axis
    (the simulation's is 0.1 x 0.05 m) misses Drake's contact point."""
    rows, _ = K.motion_rows(motion, shape)
    assert not any(r.passed for r in rows), [(r.name, r.error, r.tolerance) for r in rows]


def test_the_tolerance_does_not_follow_the_measured_coordinate(motion):
    """The budget comes from the relative motion, the prediction and the
    depth: a measured coordinate drifting by up to 4 % of its travel (a
    rolling radius 4 % off; the budget is 1.5-2 % of the travel, mostly
    Drake's step) keeps the tolerance and fails the rows."""
    rows, _ = K.motion_rows(motion)
    drift = np.linspace(0.0, 0.04, len(motion.t))
    bent = replace(
        motion,
        u_B=motion.u_B + drift * (motion.u_B - motion.u_B[0]),
        u_F=motion.u_F + drift * (motion.u_F - motion.u_F[0]),
    )
    rows_b, _ = K.motion_rows(bent)
    for r, rb in zip(rows, rows_b):
        assert rb.tolerance == r.tolerance  # exact: the same budget terms from the same motion and prediction
    assert not rows_b[0].passed and not rows_b[1].passed


def test_nearest_parameter_is_the_foot_of_the_normal():
    """Hand-derived: a point 0.3 mm inside the ellipse along the normal at u
    (Drake's point-contact point lies so between the witness points) projects back to u."""
    ell = mt.Ellipse(0.1, 0.05)
    for u in (-1.2, -0.4, 0.3, 2.0):
        q = ell.point(u) - 3e-4 * ell.tangent_normal(u)[1]
        assert K.nearest_parameter(ell, q, u + 0.2) == pytest.approx(u, abs=1e-10)


def test_support_curve_moved_into_the_support():
    """The ground's line is the same moved down; the disc's circle shrinks by the depth."""
    assert K.support_curve("ground", 1e-3).curvature(0.0) == pytest.approx(0.0, abs=1e-12)
    assert K.support_curve("disc", 1e-3).radius == pytest.approx(K.ELLIPSE_DISC - 1e-3)


def test_drake_point_contact_point_within_the_query_term():
    """The budget's contact-query term: on the flat ground Drake's point lies
    above the ellipse's lowest point, so their x agree but for the query's
    error, which POINT_QUERY bounds; and the recorder reports the state one
    step earlier (the time-step term's h max |s'|): unshifted, the error is larger."""
    t, X, rec = K.ellipse_run("point", 0.3, "ground", log_period=K.TIME_STEP)
    geo = K.ellipse_motion(t, X, rec, "hydroelastic", "ground")  # the geometric lowest point of each state
    keep = np.flatnonzero((t >= 0.02) & rec["present"][:, 0])[: len(geo.t) - 1]
    drake = -rec["point"][:, 0, 0]
    late = np.max(np.abs(drake[keep + 1] - geo.u_F[: len(keep)]))
    assert late < K.POINT_QUERY
    assert np.max(np.abs(drake[keep] - geo.u_F[: len(keep)])) > 2 * late
