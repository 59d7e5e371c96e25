"""Condition 3 at speed: D_O-dot p_B-dot and h_B against finite differences and
hand values, eq. 21 with h-hat_B and b, the state input, rest results unchanged."""

import dataclasses
import json

import numpy as np
import pytest
from conftest import GRASPS, random_grasp

import rolldrake
from rolldrake.analysis.constraints import constraint_matrices, velocity_acceleration, velocity_terms
from rolldrake.analysis.forces import condition_3, condition_3_direct, dependency
from rolldrake.analysis.grasp import GraspError, grasp_from_dict, with_zeta_dot
from rolldrake.analysis.report import condition_3_problem, zeta_dot_vector


def moved(grasp, p_B_dot, eps):
    """The grasp with every centre moved by eps times its velocity (rotations do not enter D_O)."""
    dim, k = grasp.dimension, grasp.k
    objs = tuple(
        dataclasses.replace(o, position=o.position + eps * np.asarray(p_B_dot[k * i : k * i + dim]))
        for i, o in enumerate(grasp.objects)
    )
    return dataclasses.replace(grasp, objects=objs)


@pytest.mark.parametrize("dim,seed", [(d, s) for d in (2, 3) for s in range(4)])
def test_DOdot_pB_is_the_derivative_of_D_O_along_the_motion(dim, seed):
    rng = np.random.default_rng(900 + seed)
    g = random_grasp(rng, dim, 3)
    p = rng.normal(size=g.k * g.m)  # any velocity: the formula does not assume D_O p = 0
    eps = 1e-6
    fd = (constraint_matrices(moved(g, p, eps)).D_O - constraint_matrices(moved(g, p, -eps)).D_O) @ p / (2 * eps)
    _, DOdot_pB = velocity_terms(g, p)
    # central difference: error O(eps^2 |p|^3 / r^2) ~ 1e-10, round-off ~ 1e-16 / eps = 1e-10
    assert np.allclose(DOdot_pB, fd, atol=1e-7)


def test_planar_value_is_the_centripetal_term_by_hand():
    """Two discs of radii 0.1 and 0.2 under D_O p = 0: D_O-dot p = n (r_i w_i + r_l w_l)^2 / d."""
    g = grasp_from_dict(
        {
            "dimension": 2,
            "friction": 0.5,
            "objects": [
                {"name": "a", "radius": 0.1, "mass": 1.0, "position": [0.0, 0.0]},
                {"name": "b", "radius": 0.2, "mass": 2.0, "position": [0.3, 0.0]},
            ],
            "finger_contacts": [{"finger": "f", "object": "a", "angle_deg": 180}],
            "object_contacts": [["a", "b"]],
        }
    )
    w_a, w_b = 2.0, -0.5
    s = 0.1 * w_a + 0.2 * w_b  # = 0.1: the centres' relative speed across the line of centres
    p = np.array([0.0, 0.0, w_a, 0.0, s, w_b])  # a at rest, b's centre moving so the contact point rolls
    assert np.allclose(constraint_matrices(g).D_O @ p, 0.0, atol=1e-15)  # round-off of 0.1 + 0.2 * ...
    h_B, DOdot_pB = velocity_terms(g, p)
    n = np.array([-1.0, 0.0])  # from b into a
    assert np.allclose(DOdot_pB, n * s**2 / 0.3, atol=1e-15)
    assert not np.any(h_B)  # exact: discs in world coordinates have no h_B
    # a_v: with zeta = a.x, a.y, a.phi, b.y held, b.x accelerates towards a by s^2 / d
    zeta = ("a.x", "a.y", "a.phi", "b.y")
    from rolldrake.analysis.motion import selection_matrix

    a_v = velocity_acceleration(constraint_matrices(g).D_O, selection_matrix(g, zeta), DOdot_pB)
    assert np.allclose(a_v, [0, 0, 0, -(s**2) / 0.3, 0, 0], atol=1e-12)


def test_sphere_h_B_vanishes():
    g = rolldrake.load_grasp(GRASPS / "spheres2x2.yaml")
    p = np.random.default_rng(3).normal(size=g.k * g.m)
    h_B, _ = velocity_terms(g, p)
    assert np.allclose(h_B, 0.0, atol=1e-15)  # omega x (c omega): round-off only


@pytest.mark.parametrize("name", [p.stem for p in sorted(GRASPS.glob("*.yaml"))])
def test_rest_results_are_unchanged_by_a_zero_state(name):
    g = rolldrake.load_grasp(GRASPS / f"{name}.yaml")
    rest = rolldrake.analyze(g).to_dict()
    assert rest["state"] == "rest"
    if rest["condition_2"] is False:
        return
    zero = rolldrake.analyze(with_zeta_dot(g, {rest["zeta"][0]: 0.0})).to_dict()
    assert zero.pop("state") == {"zeta_dot": {rest["zeta"][0]: 0.0}}
    rest.pop("state")
    assert zero == rest


@pytest.mark.parametrize("dim,seed", [(d, s) for d in (2, 3) for s in range(4)])
def test_at_speed_paper_form_agrees_with_direct_form(dim, seed):
    """At a random zeta-dot: eq. 21's witnesses satisfy A V lambda = b (eq. 10 with b), and
    the paper form's per-direction verdict is the direct form's."""
    rng = np.random.default_rng(700 + seed)
    g = random_grasp(rng, dim, 3, mu=0.8)
    zeta = rolldrake.analyze(g).motion.zeta
    g = with_zeta_dot(g, {z: float(rng.normal(scale=3.0)) for z in zeta})
    p = condition_3_problem(g)
    assert np.any(p.b)
    c3 = condition_3(p)
    direct, _ = condition_3_direct(p)
    for d, ok in zip(c3.directions, direct):
        assert (d.feasible and d.z >= -c3.tol) == ok
        if d.feasible:
            lam = np.zeros(p.n_lambda)
            lam[p.i1], lam[p.i2] = d.lambda_1, d.lambda_2
            scale = np.linalg.norm(p.b) + np.linalg.norm(lam)
            assert np.allclose(p.AV @ lam, p.b, atol=1e-7 * scale)  # LP round-off, relative


def test_speed_cannot_undo_condition_3():
    """Appendix III: where Condition 3 holds at rest, an internal force raises lambda_1 without
    limit, so at any speed it still holds (the margin is the same internal-force property)."""
    g = rolldrake.load_grasp(GRASPS / "fig3c.yaml")
    rest = rolldrake.analyze(g)
    for w in (1.0, 10.0, 100.0):
        r = rolldrake.analyze(with_zeta_dot(g, {"left.y": -0.1 * w, "left.phi": w, "right.y": 0.1 * w}))
        assert r.condition_3 and r.condition_3_result.unbounded
        assert r.condition_3_result.margin == rest.condition_3_result.margin  # exact: same LPs, no b in them


def test_bounded_grasp_moves_with_speed():
    """fig9's eq. 21 is bounded: its min lambda_1 changes with the state (at rest -7.85)."""
    g = rolldrake.load_grasp(GRASPS / "fig9.yaml")
    z = [rolldrake.analyze(with_zeta_dot(g, {"o1.phi": w})).to_dict()["lp_z_min"] for w in (0.0, 3.0)]
    assert abs(z[0] - rolldrake.analyze(g).to_dict()["lp_z_min"]) < 1e-9  # same LPs
    # the values docs/decisions/condition-3-at-speed.md quotes, to their printed digits
    assert abs(z[0] - -7.85) < 5e-3 and abs(z[1] - -15.7) < 5e-2


def test_pair_object_force_is_F_minus_m_R_omega_squared():
    """Eq. 11 for the at-speed validation's pair (no Drake): f_CO = F - m R Omega^2."""
    from rolldrake.simulation.validation import at_speed

    g = at_speed.pair_grasp()
    rep = rolldrake.analyze(g)
    for w in (0.0, 2.0, at_speed.critical_speed(), 5.0):
        gw = with_zeta_dot(g, at_speed.spin_zeta_dot(w))
        p = rep.motion.B @ zeta_dot_vector(gw, rep.motion)
        assert np.allclose(p[[2, 5]], w)  # both discs spin at Omega: a rigid rotation
        f = at_speed.predicted_object_force(gw, p)
        assert abs(f - (at_speed.SQUEEZE - at_speed.MASS * at_speed.RADIUS * w**2)) < 1e-12  # round-off
    A, b = dependency(*(lambda cm: (cm.D_LB, cm.D_O))(constraint_matrices(g)), rep.M_B)
    assert not np.any(b)  # exact: at rest b = 0


BAD_STATES = [
    ({"zeta_dot": {"left.q": 1.0}}, "state.zeta_dot.left.q: unknown coordinate 'q' (one of x, y, phi)"),
    ({"zeta_dot": {"middle.x": 1.0}}, "state.zeta_dot.middle.x: unknown object 'middle'"),
    ({"zeta_dot": {"left.x": "fast"}}, "state.zeta_dot.left.x: expected a number, got 'fast'"),
    ({"zeta_dot": {"left.x": 1e5}}, "state.zeta_dot.left.x: must be within +-10000, got 100000"),
    ({"zeta_dot": {}}, "state.zeta_dot: expected a mapping like {left.phi: 3.0}, got {}"),
    ({"zeta_dot": {"x": 1.0}}, "state.zeta_dot: expected keys 'object.coordinate', got 'x'"),
    ({"speed": 1.0}, "state.speed: unknown field"),
    ({}, "state.zeta_dot: missing field"),
]


@pytest.mark.parametrize("state,message", BAD_STATES)
def test_bad_state_block_is_one_line_naming_the_field(state, message):
    import yaml

    d = yaml.safe_load((GRASPS / "fig3c.yaml").read_text())
    d["state"] = state
    with pytest.raises(GraspError) as e:
        grasp_from_dict(d, source="g.yaml")
    assert str(e.value) == f"g.yaml: {message}"


def test_state_coordinate_outside_zeta_is_refused():
    import yaml

    d = yaml.safe_load((GRASPS / "fig3c.yaml").read_text())
    d["state"] = {"zeta_dot": {"right.x": 1.0}}
    g = grasp_from_dict(d, source="g.yaml")
    with pytest.raises(GraspError, match=r"^g.yaml: state.zeta_dot.right.x: not a coordinate of zeta \(left.x, "):
        rolldrake.analyze(g)


def test_state_in_the_file_is_what_json_reports(tmp_path):
    import yaml

    d = yaml.safe_load((GRASPS / "fig3c.yaml").read_text())
    d["state"] = {"zeta_dot": {"left.phi": 3.0}}
    f = tmp_path / "spin.yaml"
    f.write_text(yaml.safe_dump(d))
    out = json.loads(json.dumps(rolldrake.analyze(rolldrake.load_grasp(f)).to_dict()))
    assert out["state"] == {"zeta_dot": {"left.phi": 3.0}}


def test_condition_3_along_logged_states():
    """The tracking summary's helper: samples, the fastest state, verdicts at each."""
    from rolldrake.analysis.report import condition_3_along

    g = rolldrake.load_grasp(GRASPS / "fig3c.yaml")
    zeta = ("left.x", "left.y", "left.phi", "right.y")
    zd = np.zeros((50, 4))
    zd[30] = [0.0, -0.5, 5.0, 0.5]  # the fastest sample, not on the even spacing
    out = condition_3_along(g, zeta, zd, most=5)
    assert out["samples"] == 6 and out["holds_at_all"] is True
    assert out["fastest"]["sample"] == 30 and out["fastest"]["zeta_dot"]["left.phi"] == 5.0  # exact: copied
    g9 = rolldrake.load_grasp(GRASPS / "fig9.yaml")
    z9 = rolldrake.analyze(g9).motion.zeta
    assert condition_3_along(g9, z9, np.ones((3, 3)))["holds_at_all"] is False
    assert condition_3_along(g, zeta, np.zeros((0, 4)))["samples"] == 0
