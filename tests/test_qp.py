"""The compiled Goldfarb-Idnani QP solver (simulation/qp.py): against Drake's
Clarabel and OSQP on seeded random problems, by its own KKT conditions, on a
hand-derived case, infeasible and degenerate problems, and on the
controller's own squeeze QPs during tracking runs (against the
MathematicalProgram form, reference.squeeze_qp_reference)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from conftest import GRASPS, chain_grasp_dict
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolverOptions

from rolldrake.simulation.numerics.kernels import qp_constraints
from rolldrake.simulation.numerics.qp import INFEASIBLE, ITERATION_LIMIT, NOT_CONVEX, OPTIMAL, solve_qp, solve_qp_dual
from rolldrake.simulation.numerics.reference import squeeze_qp_reference
from rolldrake.simulation.runs.tracking import make_simulator, make_tracking_diagram
from rolldrake.simulation.scenario import Move, Scenario, load_scenario


def drake_qp(H, g, A, b, solver):
    """(success, x) from MathematicalProgram with `solver`."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(len(g), "x")
    prog.AddLinearConstraint(A, b, np.full(len(b), np.inf), x)
    prog.AddQuadraticCost(H, g, x, is_convex=True)
    options = SolverOptions()
    if isinstance(solver, OsqpSolver):  # tight, polished: OSQP's defaults stop at ~1e-3
        for name, value in (("eps_abs", 1e-10), ("eps_rel", 1e-10), ("max_iter", 200000), ("polishing", 1)):
            options.SetOption(solver.solver_id(), name, value)
    result = solver.Solve(prog, None, options)
    return result.is_success(), (result.GetSolution(x) if result.is_success() else None)


def objective(H, g, x):
    return 0.5 * x @ H @ x + g @ x


def assert_kkt(H, g, A, b, x, lam, tol=1e-9):
    """Primal and dual feasibility, complementarity, stationarity (scaled by the data)."""
    scale = 1.0 + np.abs(H).max() * np.abs(x).max() + np.abs(g).max()
    slack = A @ x - b
    assert slack.min() >= -tol * (1.0 + np.abs(b).max()), "primal feasibility"
    assert lam.min() >= 0.0, "dual feasibility"
    assert np.abs(lam * slack).max() <= tol * scale, "complementarity"
    assert np.abs(H @ x + g - A.T @ lam).max() <= tol * scale, "stationarity"


def random_problem(rng, n, m, feasible=True):
    """H SPD (condition up to ~1e3), an unconstrained minimum far outside the
    rows so that some are active; feasible: b = A x_f - slack with a third of
    the slacks zero (rows through x_f)."""
    X = rng.normal(size=(n, n))
    H = X @ X.T / n + 10.0 ** rng.uniform(-1.5, 1.5) * np.eye(n)
    A = rng.normal(size=(m, n))
    x_f = rng.normal(size=n)
    slack = rng.exponential(size=m) * (rng.random(m) > 1 / 3)
    b = A @ x_f - slack
    g = -H @ (x_f + 3.0 * rng.normal(size=n))
    if not feasible:  # Farkas: a nonnegative combination of rows is zero while that of b is positive
        k = min(m, n + 1)
        y = rng.uniform(0.5, 2.0, size=k)
        A[k - 1] = -(y[: k - 1] @ A[: k - 1]) / y[k - 1]
        b[:k] = A[:k] @ x_f + rng.uniform(0.1, 1.0, size=k)  # sum y_i b_i > 0 = sum y_i A_i x
    return H, g, A, b


SIZES = [(1, 1), (1, 6), (2, 3), (3, 15), (5, 5), (6, 40), (12, 60), (20, 120), (40, 300)]


@pytest.mark.parametrize("n,m", SIZES)
def test_random_problems_match_clarabel_and_osqp(n, m):
    rng = np.random.default_rng(1000 * n + m)
    active_seen = 0
    for _ in range(6):
        H, g, A, b = random_problem(rng, n, m)
        x, lam, status, _ = solve_qp_dual(H, g, A, b, 0)
        assert status == OPTIMAL
        assert_kkt(H, g, A, b, x, lam)
        active_seen += int(np.sum(lam > 1e-9))
        f = objective(H, g, x)
        for solver in (ClarabelSolver(), OsqpSolver()):
            ok, x_ref = drake_qp(H, g, A, b, solver)
            assert ok, solver
            assert np.abs(x - x_ref).max() <= 1e-6 * (1.0 + np.abs(x_ref).max()), solver
            f_ref = objective(H, g, x_ref)
            assert abs(f - f_ref) <= 1e-6 * (1.0 + abs(f_ref)), solver
            assert f <= f_ref + 1e-9 * (1.0 + abs(f_ref))  # exact: no worse than an iterative solver
        assert np.allclose(solve_qp(H, g, A, b)[0], x, rtol=0, atol=0)
    assert active_seen >= 2  # the rows matter (not only the unconstrained minimum)


@pytest.mark.parametrize("n,m", [(1, 2), (2, 3), (4, 9), (10, 40), (30, 200)])
def test_random_infeasible_problems_are_detected(n, m):
    rng = np.random.default_rng(7 * n + m)
    for _ in range(4):
        H, g, A, b = random_problem(rng, n, m, feasible=False)
        _, status = solve_qp(H, g, A, b)
        assert status == INFEASIBLE
        ok, _ = drake_qp(H, g, A, b, ClarabelSolver())
        assert not ok  # Clarabel agrees


def test_hand_derived_two_dimensional_case():
    """min 1/2 |x|^2 - 2 x_1 s.t. x_1 + x_2 <= 1, x_2 >= -1: the unconstrained
    minimum (2, 0) projects onto x_1 + x_2 = 1 at (1.5, -0.5); x - (2, 0) =
    -lam (1, 1) gives lam = 0.5; the second row is slack (lam = 0)."""
    H, g = np.eye(2), np.array([-2.0, 0.0])
    A, b = np.array([[-1.0, -1.0], [0.0, 1.0]]), np.array([-1.0, -1.0])
    x, lam, status, _ = solve_qp_dual(H, g, A, b, 0)
    assert status == OPTIMAL
    assert np.allclose(x, [1.5, -0.5], atol=1e-14)
    assert np.allclose(lam, [0.5, 0.0], atol=1e-14)
    # scaling a row scales its multiplier inversely, not the solution
    x2, lam2, _, _ = solve_qp_dual(H, g, np.array([[-4.0, -4.0], [0.0, 1.0]]), np.array([-4.0, -1.0]), 0)
    assert np.allclose(x2, x, atol=1e-14) and np.allclose(lam2, [0.125, 0.0], atol=1e-14)


def test_one_variable():
    """n = 1 (n_k = 1): x = max(-g/h, max over a_j > 0 of b_j/a_j) when that
    is below min over a_j < 0 of b_j/a_j; h = 2, g = -2 (minimum at 1)."""
    H, g = np.array([[2.0]]), np.array([-2.0])
    for A, b, want in (
        ([[1.0], [1.0]], [0.5, -3.0], 1.0),  # both slack
        ([[1.0], [2.0], [-1.0]], [3.0, 4.0, -5.0], 3.0),  # x >= 3, x >= 2, x <= 5
        ([[-1.0], [1.0]], [-0.25, -1.0], 0.25),  # x <= 0.25
    ):
        x, status = solve_qp(H, g, np.array(A), np.array(b))
        assert status == OPTIMAL and abs(x[0] - want) < 1e-14
    assert solve_qp(H, g, np.array([[1.0], [-1.0]]), np.array([3.0, -2.0]))[1] == INFEASIBLE  # x >= 3, x <= 2


def test_infeasible_hand_cases():
    H, g = np.eye(2), np.zeros(2)
    # x_1 >= 1 and x_1 <= 0
    assert solve_qp(H, g, np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([1.0, 0.0]))[1] == INFEASIBLE
    # a triangle turned inside out: x_1 >= 1, x_2 >= 1, x_1 + x_2 <= 1
    A = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
    assert solve_qp(H, g, A, np.array([1.0, 1.0, -1.0]))[1] == INFEASIBLE
    # the same triangle the right way round is feasible: a vertex (1, 1) with x_1 + x_2 <= 3
    x, status = solve_qp(H, g, A, np.array([1.0, 1.0, -3.0]))
    assert status == OPTIMAL and np.allclose(x, [1.0, 1.0], atol=1e-14)


def test_degenerate_rows():
    """Duplicate and parallel rows, zero rows, more active rows than
    variables, rows all slack at the unconstrained minimum."""
    rng = np.random.default_rng(3)
    H, g, A, b = random_problem(rng, 6, 20)
    x0, lam0, status, _ = solve_qp_dual(H, g, A, b, 0)
    assert status == OPTIMAL and np.sum(lam0 > 1e-9) >= 1
    act = np.flatnonzero(lam0 > 1e-9)
    cases = {
        "duplicates": (np.vstack([A, A[act], A[act]]), np.r_[b, b[act], b[act]]),
        "parallel, scaled": (np.vstack([A, 3.0 * A[act]]), np.r_[b, 3.0 * b[act]]),
        "parallel, looser": (np.vstack([A, A[act]]), np.r_[b, b[act] - 0.1]),
        "zero rows, b <= 0": (np.vstack([A, np.zeros((2, 6))]), np.r_[b, 0.0, -1.0]),
    }
    for name, (A2, b2) in cases.items():
        x, lam, status, _ = solve_qp_dual(H, g, A2, b2, 0)
        assert status == OPTIMAL, name
        assert np.allclose(x, x0, atol=1e-9 * (1 + np.abs(x0).max())), name
        assert_kkt(H, g, A2, b2, x, lam)
    # a parallel row that is tighter takes over: the solution moves, and matches Clarabel
    A2, b2 = np.vstack([A, A[act[0]]]), np.r_[b, b[act[0]] + 0.1]
    x, lam, status, _ = solve_qp_dual(H, g, A2, b2, 0)
    assert status == OPTIMAL and lam[-1] > 0
    assert lam[act[0]] == 0.0  # exact: a row outside the active set keeps lam = 0.0
    assert_kkt(H, g, A2, b2, x, lam)
    assert np.allclose(x, drake_qp(H, g, A2, b2, ClarabelSolver())[1], atol=1e-6)
    # a zero row with b > 0 can never hold
    assert solve_qp(H, g, np.vstack([A, np.zeros(6)]), np.r_[b, 1e-3])[1] == INFEASIBLE
    # three rows through the optimum in 2-D (x_1 >= 1, x_2 >= 1, x_1 + x_2 >= 2, and the same
    # again): a degenerate vertex whose multipliers are not unique
    A3 = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [2.0, 2.0]])
    x, lam, status, _ = solve_qp_dual(np.eye(2), np.zeros(2), A3, np.array([1.0, 1.0, 2.0, 1.0, 4.0]), 0)
    assert status == OPTIMAL and np.allclose(x, [1.0, 1.0], atol=1e-14)
    assert_kkt(np.eye(2), np.zeros(2), A3, np.array([1.0, 1.0, 2.0, 1.0, 4.0]), x, lam)
    # every row slack at the unconstrained minimum -H^-1 g: that is the answer, no step taken
    x_u = -np.linalg.solve(H, g)
    x, lam, status, iterations = solve_qp_dual(H, g, A, A @ x_u - 1.0, 0)
    assert status == OPTIMAL and iterations == 0 and not lam.any()
    assert np.allclose(x, x_u, rtol=1e-12, atol=1e-12)


def test_other_statuses():
    H, g = np.eye(2), np.zeros(2)
    A, b = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 2.0]]), np.array([1.0, 1.0, 4.0])
    assert solve_qp_dual(H, g, A, b, 0)[2] == OPTIMAL
    assert solve_qp_dual(H, g, A, b, 1)[2] == ITERATION_LIMIT  # needs more than one step
    assert solve_qp(np.array([[1.0, 2.0], [2.0, 1.0]]), g, A, b)[1] == NOT_CONVEX  # indefinite
    assert solve_qp(np.array([[1.0, 0.0], [0.0, np.nan]]), g, A, b)[1] == NOT_CONVEX


# --- the controller's squeeze QPs ---------------------------------------------


def chain_scenario(tmp_path, m):
    p = tmp_path / f"chain{m}.yaml"
    p.write_text(yaml.safe_dump(chain_grasp_dict(m)))
    return Scenario(grasp=str(p), moves=[Move("d0.y", 0.02)])


SQUEEZE_RUNS = {
    "fig6": lambda tmp: load_scenario(),
    "disc3": lambda tmp: Scenario(grasp=str(GRASPS / "disc3.yaml")),
    "chain4": lambda tmp: chain_scenario(tmp, 4),
}


@pytest.mark.parametrize("name", list(SQUEEZE_RUNS))
def test_controller_squeeze_matches_the_mathematical_program(name, tmp_path):
    """At states along the first 0.2 s of a tracking run: the controller's
    compiled squeeze (qp.squeeze_qp) equals the MathematicalProgram with
    Clarabel on the same rows (reference.squeeze_qp_reference), with the
    scenario's tangential weight and without it; its k_B is feasible and
    some rows (normal or cone) are active."""
    sc = SQUEEZE_RUNS[name](tmp_path)
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    root = sim.get_mutable_context()
    c = ts.controller
    c_ctx = c.GetMyContextFromRoot(root)
    f, squeeze = sc.internal_force, c._squeeze
    assert squeeze.tangential_weight == f.tangential_weight and squeeze.friction_margin == f.friction_margin
    active = 0
    for t in (0.0, 0.05, 0.1, 0.2):
        sim.AdvanceTo(t)
        x = ts.plant.GetPositionsAndVelocities(ts.plant.GetMyContextFromRoot(root))
        geom, desired = ts.estimator.geometry(x), c.desired_input.Eval(c_ctx)
        rows, lows, N, _, T, toff = squeeze_rows(c, x, geom, desired)
        assert N.shape[1] >= 1
        for w in (f.tangential_weight, 0.0):
            c._squeeze = squeeze._replace(tangential_weight=w)
            got = c.internal_force_qp(x, geom, desired)
            assert got is not None
            # Clarabel's default tolerances (as the controller used it) stop ~1e-6 short of the
            # active rows; with tight ones it converges onto the compiled (exact) solution
            for tol, rtol in ((None, 1e-5), (1e-11, 1e-8)):
                want = squeeze_qp_reference(rows, lows, N, T, toff, geom.u, w, tol)
                assert want is not None
                assert np.allclose(got, want, rtol=rtol, atol=rtol * np.abs(want).max()), (t, w, tol)
            k = N.T @ _world(got, geom.u)  # N is orthonormal: k_B back from N_B k_B
            slack = rows @ k - lows
            assert slack.min() >= -1e-9 * (1 + np.abs(lows).max())
            active += int(np.sum(slack < 1e-7 * (1 + np.abs(lows).max())))
        c._squeeze = squeeze
    assert active >= 4
    assert c.qp_failures(c_ctx) == 0


def _world(local, u):
    from rolldrake.simulation.numerics.kernels import internal_world

    return internal_world(local, u)


def squeeze_rows(c, x, geom, desired):
    """`kernels.qp_constraints` on the controller's data at state x:
    (rows, lows, N, f_0, T, t)."""
    return qp_constraints(c._dynamics.stacked(x), c._consts_t, tuple(geom), desired, c._gains_t, tuple(c._squeeze))


def test_controller_squeeze_reports_infeasible_as_none():
    """A negative friction margin turns every cone inside out: its two edge
    rows add up to f_n <= 0 against the row f_n >= min_normal > 0. The
    compiled squeeze and the MathematicalProgram both say None."""
    sc = load_scenario()
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    root = sim.get_mutable_context()
    c = ts.controller
    x = ts.plant.GetPositionsAndVelocities(ts.plant.GetMyContextFromRoot(root))
    geom, desired = ts.estimator.geometry(x), c.desired_input.Eval(c.GetMyContextFromRoot(root))
    f, squeeze = sc.internal_force, c._squeeze
    c._squeeze = squeeze._replace(friction_margin=-0.5)  # cones turned inside out: nothing fits
    rows, lows, N, _, T, toff = squeeze_rows(c, x, geom, desired)
    assert c.internal_force_qp(x, geom, desired) is None
    assert squeeze_qp_reference(rows, lows, N, T, toff, geom.u, f.tangential_weight) is None
    c._squeeze = squeeze


def test_fig6_run_is_the_same_with_the_mathematical_program(monkeypatch):
    """0.3 s of the Fig. 6 run with the compiled squeeze and with the
    MathematicalProgram + Clarabel one (the controller before the compiled
    solver): the same zeta to 1e-9 and squeezes to Clarabel's tolerance."""
    from rolldrake.simulation.runs.tracking import simulate_tracking
    from rolldrake.simulation.systems.controller import RollingController

    def clarabel(self, dyn, geom, desired):
        rows, lows, N, _, T, t = qp_constraints(
            dyn, self._consts_t, tuple(geom), desired, self._gains_t, tuple(self._squeeze)
        )
        return squeeze_qp_reference(rows, lows, N, T, t, geom.u, self._squeeze.tangential_weight)

    logs = []
    for patch in (False, True):
        if patch:
            monkeypatch.setattr(RollingController, "_qp_solve", clarabel)
        sc = load_scenario()
        sc.duration = 0.3
        result = simulate_tracking(make_tracking_diagram(sc, None), sc, progress=False)
        assert result.failure is None
        logs.append(result.log)
    a, b = logs
    assert a["t"].size == b["t"].size > 30
    assert np.abs(a["zeta"] - b["zeta"]).max() < 1e-9
    assert np.abs(a["internal_force"] - b["internal_force"]).max() < 1e-5 * np.abs(b["internal_force"]).max()
    assert np.abs(b["internal_force"]).max() > 4.0  # a squeeze was applied (min_normal 4 N)


def test_no_internal_force_squeeze_is_f_0_alone():
    """Ker W = {0} (Fig. 3(a), I_I = 0, simulated with force): the squeeze is
    zero when f_0 alone meets the rows and None otherwise, as in the
    reference; a least normal force of 1 kN cannot be met by f_0."""
    from rolldrake.simulation.scenario import Scenario

    sc = Scenario(grasp=str(GRASPS / "fig3a.yaml"))
    ts = make_tracking_diagram(sc, None, force=True)
    sim = make_simulator(ts, sc)
    root = sim.get_mutable_context()
    c = ts.controller
    x = ts.plant.GetPositionsAndVelocities(ts.plant.GetMyContextFromRoot(root))
    geom, desired = ts.estimator.geometry(x), c.desired_input.Eval(c.GetMyContextFromRoot(root))
    seen = set()
    for fmin, margin in ((0.0, 1.0), (1e3, 1.0)):
        c._squeeze = c._squeeze._replace(min_normal=fmin, friction_margin=margin)
        rows, lows, N, _, T, toff = squeeze_rows(c, x, geom, desired)
        assert N.shape[1] == 0
        got, want = c.internal_force_qp(x, geom, desired), squeeze_qp_reference(rows, lows, N, T, toff, geom.u, 0.0)
        assert (got is None) == (want is None)
        if got is not None:
            assert np.array_equal(got, np.zeros(2 * len(geom.u))) and np.array_equal(want, got)
        seen.add(got is None)
    assert True in seen  # the 1 kN case is refused
