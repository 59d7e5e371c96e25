"""Condition 3: paper form (eq. 21) against the direct form, hand checks,
unbounded/infeasible handling, the margin, and eq. 11."""

import copy

import numpy as np
import pytest
import yaml
from conftest import GRASPS, random_grasp, random_grasp_dict

import rolldrake
from rolldrake.analysis import forces
from rolldrake.analysis.forces import condition_3, condition_3_direct
from rolldrake.analysis.grasp import GraspError, grasp_from_dict
from rolldrake.analysis.report import condition_3_problem
from rolldrake.simulation.numerics.contact_map import object_contact_force


def load(name):
    return rolldrake.load_grasp(GRASPS / f"{name}.yaml")


@pytest.mark.parametrize("dim,m,seed", [(d, m, s) for d in (2, 3) for m in (1, 2, 3) for s in range(5)])
def test_paper_form_agrees_with_direct_form(dim, m, seed):
    g = random_grasp(np.random.default_rng(500 + seed), dim, m, fingers_per_object=(1, 3), mu=0.8)
    r = rolldrake.analyze(g)
    if not r.condition_2:
        pytest.fail("random trees always satisfy Condition 2")
    p = condition_3_problem(g)
    paper = condition_3(p)
    direct, strict_internal = condition_3_direct(p)
    # per direction: eq. 21 has a solution with lambda_1 >= 0  <=>  direct form feasible
    for d, ok in zip(paper.directions, direct):
        assert (d.feasible and (len(p.i1) == 0 or d.z >= -paper.tol)) == ok
    if dim == 2:
        # planar V_1 is exactly the object-contact edges, so the pair test is the
        # direct form's strictly positive internal force on the object contacts
        assert paper.satisfied == (all(direct) and strict_internal)


def test_random_grasps_cover_both_verdicts():
    verdicts = set()
    for seed in range(30):
        g = random_grasp(np.random.default_rng(seed), 2, 2, fingers_per_object=(1, 2), mu=0.8)
        verdicts.add(rolldrake.analyze(g).condition_3)
    assert verdicts == {True, False}


def test_fig3a_directions_by_hand():
    """(a) has I_I = 0 and square D_B: f_C = D_B^-T M_B B e is unique; a direction
    is reachable iff its cone multipliers V^-1 f_C are all non-negative."""
    g = load("fig3a")
    p = condition_3_problem(g)
    res = condition_3(p)
    assert p.D_B.shape == (6, 6) and p.V.shape == (6, 6)
    for d, (k, sign, e) in zip(res.directions, p.targets()):
        lam = np.linalg.solve(p.V, np.linalg.solve(p.D_B.T, p.M_B @ p.B @ e))
        assert d.feasible == bool(np.all(lam >= -1e-9)), (k, sign, lam)
        if d.feasible:
            assert np.allclose(np.r_[d.lambda_2, d.lambda_1][np.argsort(np.r_[p.i2, p.i1])], lam)
    assert not res.unbounded and res.margin == 0.0  # exact: a failing Condition 3 returns the literal 0.0
    assert res.satisfied is False


def test_fig3c_is_unbounded_and_witnesses_pass_pair_test():
    res = condition_3(condition_3_problem(load("fig3c")))
    assert res.satisfied and res.unbounded
    assert res.pair_k is not None
    # the capped witnesses reach the cap: lambda_1 can grow without limit
    assert all(np.isclose(d.z, res.z_cap) for d in res.directions)


def test_margin_witness_is_an_internal_force_inside_the_shrunk_cones():
    """The squeeze that attains the margin is internal (eq. 13), presses every
    contact, and its tangential force is at most (1 - margin) mu f_n everywhere."""
    for name in ("fig3c", "spheres2x2", "sphere3", "chain3"):
        p = condition_3_problem(load(name))
        res = condition_3(p)
        f, y = res.squeeze, res.squeeze_lambda
        assert np.allclose(p.D_B.T @ f, 0, atol=1e-9), name
        assert np.all(y >= -1e-9) and np.allclose((p.V_n + res.squeeze_kappa * p.V_t) @ y, f)
        c = p.V.shape[0] // len(p.cone_sizes)
        g = load(name)
        mus = [fc.friction for fc in g.finger_contacts] + [oc.friction for oc in g.object_contacts]
        for k, mu in enumerate(mus):
            fk = f[c * k : c * k + c]
            force = fk[: 2 if c == 2 else 3]
            normal = p.V_n[c * k : c * k + (2 if c == 2 else 3), sum(p.cone_sizes[:k])]
            fn = force @ normal
            ft = np.linalg.norm(force - fn * normal)
            assert fn > 0, (name, k)
            assert ft <= (1 - res.margin + forces.KAPPA_FLOOR) * mu * fn * (1 + 1e-9) + 1e-12, (name, k)


def _two_finger_disc(beta_deg: float, mu: float) -> dict:
    """One disc squeezed by two fingers whose contact points are the ends of a
    vertical chord at beta from the diameter through them: the only internal
    force runs along the chord, at beta from each contact normal, so it needs
    |f_t| / f_n = tan(beta): margin 1 - tan(beta) / mu (0 if tan(beta) > mu)."""
    return {
        "dimension": 2,
        "friction": mu,
        "objects": [{"name": "disc", "radius": 0.1, "mass": 1.0, "position": [0.0, 0.0]}],
        "finger_contacts": [
            {"finger": "top", "object": "disc", "angle_deg": 90.0 + beta_deg},
            {"finger": "bottom", "object": "disc", "angle_deg": 270.0 - beta_deg},
        ],
    }


@pytest.mark.parametrize("mu", [0.5, 1.0, 2.0])
def test_margin_of_a_two_finger_squeeze_by_hand(mu):
    beta = np.radians(20.0)
    r = rolldrake.analyze(rolldrake.analysis.grasp_from_dict(_two_finger_disc(20.0, mu)))
    assert r.condition_3
    assert np.isclose(r.condition_3_result.margin, 1 - np.tan(beta) / mu, atol=1e-9)


def test_margin_is_zero_where_condition_3_fails():
    r = rolldrake.analyze(rolldrake.analysis.grasp_from_dict(_two_finger_disc(20.0, 0.3)))  # tan 20 deg = 0.364 > 0.3
    assert r.condition_3 is False and r.condition_3_result.margin == 0.0  # exact: literal 0.0 on failure
    for name in ("fig3a", "fig3b", "fig9"):
        r = rolldrake.analyze(load(name))
        assert r.condition_3 is False and r.to_dict()["margin"] == 0.0  # exact: literal 0.0


def test_margin_is_one_for_a_frictionless_squeeze():
    """Fig. 3(c)'s fingers push through the disc centres: a pure normal squeeze
    holds it, so no friction is needed at any mu (margin 1)."""
    for mu in (0.05, 0.5, 3.0):
        res = rolldrake.analyze(
            rolldrake.analysis.grasp_from_dict({**_fig3c_dict(), "friction": mu})
        ).condition_3_result
        assert res.margin == 1.0 and res.squeeze_kappa <= 1e-9


def test_margin_orders_grasps_by_friction():
    """Where the squeeze needs friction, the margin grows with friction by far
    more than round-off, as the definition predicts: mu -> c mu turns the
    needed ratio kappa* = 1 - margin into kappa*/c, so (1 - margin) mu is the
    same at every mu (here to the LP grid's resolution)."""
    base = {**_fig3c_dict()}
    base["finger_contacts"] = [dict(f) for f in base["finger_contacts"]]
    base["finger_contacts"][0]["angle_deg"] = 170.0  # both fingers of the left disc above the line of centres
    sphere = yaml.safe_load((GRASPS / "sphere3.yaml").read_text())
    for d in (base, sphere):
        mus = np.array([0.5, 1.0, 2.0])
        margins = np.array(
            [
                rolldrake.analyze(rolldrake.analysis.grasp_from_dict({**d, "friction": mu})).condition_3_result.margin
                for mu in mus
            ]
        )
        assert np.all(np.diff(margins) > 0.03), margins
        needed = (1 - margins) * mus
        assert np.allclose(needed, needed[0], rtol=0.02), needed


def _fig3c_dict():
    import yaml

    return yaml.safe_load((GRASPS / "fig3c.yaml").read_text())


def test_gravity_is_a_zeta_acceleration():
    """A uniform translation satisfies every object contact (in range B), so
    holding the objects against gravity is one zeta-ddot: Condition 3 at rest
    without gravity covers the case with gravity."""
    for name in ("fig3c", "fig9", "spheres2x2"):
        r = rolldrake.analyze(load(name))
        k = r.grasp.k
        g_stack = np.tile(np.r_[0, -9.81, 0] if k == 3 else np.r_[0, 0, -9.81, 0, 0, 0], r.grasp.m)
        zeta_g = np.linalg.lstsq(r.motion.B, g_stack, rcond=None)[0]
        assert np.allclose(r.motion.B @ zeta_g, g_stack)


def test_object_contact_force_eq11_keeps_contacts():
    rng = np.random.default_rng(7)
    r = rolldrake.analyze(load("fig9"))
    cm, M = r.matrices, r.M_B
    f_CB = rng.normal(size=cm.D_LB.shape[0])
    f_CO = object_contact_force(cm.D_LB, cm.D_O, M, f_CB)
    pdd = np.linalg.solve(M, cm.D_LB.T @ f_CB + cm.D_O.T @ f_CO)
    assert np.allclose(cm.D_O @ pdd, 0, atol=1e-10)  # second derivative of eq. 9 at rest


def test_condition_3_not_judged_without_condition_2():
    r = rolldrake.analyze(load("fig3d"))
    assert r.condition_2 is False and r.condition_3 is None
    d = r.to_dict()
    assert d["condition_3"] is None and d["margin"] is None


@pytest.mark.parametrize("name", ["fig3c", "fig9", "sphere3", "spheres2x2"])
def test_witnesses_solve_the_papers_dense_eq21(name):
    """Every witness of the posed LP satisfies the paper's eliminated form:
    lambda_1 = -(A V_1)^-1 A V_2 lambda_2 (eq. 20) and M_B B e = H lambda_2."""
    p = condition_3_problem(load(name))
    res = condition_3(p)
    P, H = p.eq21_dense()
    if len(p.i1):
        AV1 = p.AV[:, p.i1]
        assert np.linalg.matrix_rank(AV1) == AV1.shape[0] == AV1.shape[1]
    for d, (_, _, e) in zip(res.directions, p.targets()):
        if not d.feasible:
            continue
        assert np.allclose(P @ d.lambda_2, d.lambda_1, atol=1e-7 * p.scale)
        assert np.allclose(H @ d.lambda_2, p.M_B @ p.B @ e, atol=1e-7 * p.scale)
        assert np.all(d.lambda_2 >= -p.tol)
        if len(p.i1):
            assert np.isclose(d.z, min(d.lambda_1.min(), p.z_cap), atol=1e-6 * p.scale)


def test_cone_edges_are_inscribed():
    """Eqs. 16-17: every edge lies on or inside the true cone; planar edges are
    exactly its boundary, spatial force edges touch the circle |f_t| = mu f_n."""
    from rolldrake.analysis.cones import cone_edges

    rng = np.random.default_rng(11)
    for _ in range(20):
        mu = rng.uniform(0.2, 1.2)
        n2 = rng.normal(size=2)
        n2 /= np.linalg.norm(n2)
        V = cone_edges(n2, mu)
        for v in V.T:
            fn = v @ n2
            ft = v @ np.array([-n2[1], n2[0]])
            assert np.isclose(fn, 1.0) and np.isclose(abs(ft), mu)
        n3 = rng.normal(size=3)
        n3 /= np.linalg.norm(n3)
        nu = rng.uniform(0.0, 0.01)
        V = cone_edges(n3, mu, 8, nu)
        assert V.shape == (4, 10)
        for v in V.T:
            f, m = v[:3], v[3]
            fn = f @ n3
            ft = np.linalg.norm(f - fn * n3)
            assert np.isclose(fn, 1.0) and ft <= mu * fn + 1e-12 and abs(m) <= nu * fn + 1e-12
        assert np.allclose(np.linalg.norm(V[:3, :8] - n3[:, None], axis=0), mu)  # on the boundary circle


def test_interior_witnesses_agree_with_the_lps(rng, monkeypatch):
    """Large grasps take eq. 21's witnesses from an interior internal force
    (no LP per direction): forced on small random grasps, the verdicts, the
    optima z and unboundedness equal the LPs', and each witness solves eq. 21."""
    from rolldrake.analysis import forces

    seen_fast = 0
    for dim, m, loops in ((2, 2, 0), (2, 4, 1), (3, 2, 0), (2, 6, 0), (3, 3, 0), (2, 3, 0)):
        p = condition_3_problem(random_grasp(rng, dim, m, loops=loops, mu=1.0))
        lp = condition_3(p)
        monkeypatch.setattr(forces, "LARGE_LP_ENTRIES", 0)
        fast = forces._interior_witnesses(p, np.array([e for _, _, e in p.targets()]))
        res = condition_3(p)
        monkeypatch.setattr(forces, "LARGE_LP_ENTRIES", 20_000)
        assert (res.satisfied, res.unbounded) == (lp.satisfied, lp.unbounded)
        assert [d.feasible for d in res.directions] == [d.feasible for d in lp.directions]
        if fast is None:
            continue
        seen_fast += 1
        for d, dl, (_, _, e) in zip(res.directions, lp.directions, p.targets()):
            assert np.isclose(d.z, dl.z, rtol=1e-6)
            lam = np.zeros(p.n_lambda)
            lam[p.i1], lam[p.i2] = d.lambda_1, d.lambda_2
            assert np.allclose(p.DBtV @ lam, p.M_B @ p.B @ e, atol=1e-8 * p.scale)
            assert np.all(d.lambda_2 >= -1e-9 * p.scale) and np.all(d.lambda_1 >= d.z - 1e-9 * p.scale)
    assert seen_fast >= 3


def test_program_clp_gives_up_on_is_solved_and_agrees_with_its_neighbours():
    """A symmetric Fig. 3(a)-kind grasp at 220 / -40 deg made CLP end with
    kSolverSpecificError (a bug exit); the program is then solved by
    Clarabel, and its answer is the one of the grasps 1 deg either side."""
    base = yaml.safe_load((GRASPS / "lift.yaml").read_text())

    def infeasible(a):
        g = {
            **base,
            "finger_contacts": [
                {**base["finger_contacts"][0], "angle_deg": a},
                {**base["finger_contacts"][1], "angle_deg": -(a - 180)},
            ],
        }
        d = rolldrake.analyze(rolldrake.analysis.grasp_from_dict(g)).to_dict()
        return d["condition_3"], set(d["infeasible_directions"])

    at = infeasible(220.0)
    assert at == infeasible(219.0) == infeasible(221.0)
    assert not at[0] and len(at[1]) == 6


#: The bisection (`forces.friction_margin_bisection`) brackets kappa* to 16**-3 from above;
#: the exact kappa* is certified to KAPPA_CERTIFY (1 + kappa) from below (simplex.kappa_certified).
BISECTION_TOL = 16.0**-3 + 1e-9
EXACT_TOL = 2e-6


def _exact_against_bisection(p, where):
    """Exact kappa* within the bisection's bracket, and its witness an internal force
    inside the cones of friction kappa* mu with every normal force >= MARGIN_W_RTOL."""
    ke, ky, ye = forces.friction_margin(p)
    kb, _, yb = forces.friction_margin_bisection(p)
    assert (ye is None) == (yb is None), where
    if ye is None:
        return None
    assert -EXACT_TOL <= kb - ke <= BISECTION_TOL, (where, ke, kb)
    f = p.V_kappa_times(ky, ye)
    # D_B^T f = 0 to round-off of multipliers of order one
    assert np.abs(p.D_B.T @ f).max() < 1e-9, where
    fn, ft = ye[0::2] + ye[1::2], np.abs(ye[0::2] - ye[1::2]) * ky
    assert np.all(fn >= forces.MARGIN_W_RTOL * (1 - 1e-6)) and np.all(ye <= 1 + 1e-9), where
    # in the cones of friction kappa* mu, to the round-off of CLP's multipliers (>= -1e-11 in the fallback)
    assert np.all(ft <= ke * fn * (1 + 1e-9) + 1e-9), where
    return ke


def test_exact_margin_equals_the_bisection_on_table_1_and_random_grasps(rng):
    """kappa* from Dinkelbach's iteration (forces.friction_margin) against the bisection
    it replaced, on the Table I grasps and their perturbations (friction, finger angles)
    and on random trees of discs; some of each need friction (0 < kappa* < 1)."""
    inside = 0
    for name in ("fig3a", "fig3b", "fig3c", "fig3d", "chain3", "disc3", "unequal2"):
        d0 = yaml.safe_load((GRASPS / f"{name}.yaml").read_text())
        for trial in range(25):
            d = copy.deepcopy(d0)
            if trial:
                d["friction"] = float(rng.uniform(0.02, 1.2))
                for f in d["finger_contacts"]:
                    f["angle_deg"] = float(rng.uniform(0, 360)) if rng.random() < 0.6 else f["angle_deg"]
            try:
                p = condition_3_problem(grasp_from_dict(d, name))
            except (GraspError, ValueError):
                continue
            k = _exact_against_bisection(p, (name, trial))
            inside += k is not None and 0 < k < 1
    for trial in range(40):
        try:
            p = condition_3_problem(grasp_from_dict(random_grasp_dict(rng, 2, int(rng.integers(1, 4)))))
        except (GraspError, ValueError):
            continue
        k = _exact_against_bisection(p, ("random", trial))
        inside += k is not None and 0 < k < 1
    assert inside >= 30, inside
