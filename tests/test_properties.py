"""Invariants on seeded random planar and spatial grasps."""

import numpy as np
import pytest
from conftest import random_grasp

import rolldrake
from rolldrake.analysis.constraints import constraint_matrices
from rolldrake.analysis.grasp import Grasp
from rolldrake.analysis.motion import eq6, motion, selection_matrix
from rolldrake.analysis.rank import null_space, numerical_rank

CASES = [(dim, m, seed) for dim in (2, 3) for m in (1, 2, 3, 5) for seed in range(4)]


@pytest.mark.parametrize("dim,m,seed", CASES)
def test_rank_identities(dim, m, seed):
    g = random_grasp(np.random.default_rng(seed), dim, m)
    r = rolldrake.analyze(g)
    c = 2 if dim == 2 else 4
    # rank[-D_L D_B] = 4n + rank D_O (2n planar), computed by separate SVDs
    assert r.rank_DL_DB.rank == c * g.n + r.rank_D_O.rank
    # I_M = 6m - rank D_O (3m planar)
    assert r.I_M == (3 if dim == 2 else 6) * m - r.rank_D_O.rank
    assert r.I_IO <= r.I_I
    # D_O B = 0, B has full column rank I_M
    B = r.motion.B
    assert np.allclose(r.matrices.D_O @ B, 0, atol=1e-10)
    assert numerical_rank(B).rank == r.I_M
    # Condition 1 <=> D_B has full column rank (Ker D_LB n Ker D_O = 0)
    assert r.condition_1 == (r.rank_D_B.rank == (3 if dim == 2 else 6) * m)


def _with_zeta(g: Grasp, zeta):
    return Grasp(**{**g.__dict__, "zeta": tuple(zeta)})


@pytest.mark.parametrize("dim,m,seed", [c for c in CASES if c[1] > 1])
def test_theorem_1_independent_of_zeta(dim, m, seed):
    """Two zeta selections give the same p_LF-dot and p_B-dot (Theorem 1)."""
    rng = np.random.default_rng(100 + seed)
    g = random_grasp(rng, dim, m)
    cm = constraint_matrices(g)
    I_M = cm.DL_DB.shape[1] - numerical_rank(cm.DL_DB).rank
    first = motion(g, cm, I_M)
    # a second selection: greedy over a shuffled coordinate order
    names = [f"{o.name}.{c}" for o in g.objects for c in g.coords]
    order = rng.permutation(len(names))
    rows, zeta2 = cm.D_O, []
    for k in order:
        e = selection_matrix(g, (names[k],))
        if numerical_rank(np.vstack([rows, e])).rank > numerical_rank(rows).rank:
            rows = np.vstack([rows, e])
            zeta2.append(names[k])
    second = motion(_with_zeta(g, zeta2), cm, I_M)
    # any admissible object velocity: p_B-dot in Ker D_O
    pB = null_space(cm.D_O) @ rng.normal(size=I_M)
    z1, z2 = first.E_B @ pB, second.E_B @ pB
    assert np.allclose(first.B @ z1, pB, atol=1e-9) and np.allclose(second.B @ z2, pB, atol=1e-9)
    assert np.allclose(first.L @ z1, second.L @ z2, atol=1e-9)
    assert np.allclose(first.L @ z1, cm.D_LB @ pB, atol=1e-9)
    # and B, L from eq. 6 literally (pseudo-inverse of the full matrix) agree
    L6, B6 = eq6(cm, np.zeros((I_M, cm.D_LB.shape[0])), second.E_B)
    assert np.allclose(B6, second.B, atol=1e-8) and np.allclose(L6, second.L, atol=1e-8)


def test_rejects_dependent_zeta(rng):
    from rolldrake.analysis.grasp import GraspError

    g = rolldrake.load_grasp(__import__("conftest").GRASPS / "fig3c.yaml")
    # x_B2 = x_B1 under the rolling contact: (x_B1, y_B1, phi_B1, x_B2) is not admissible
    bad = _with_zeta(g, ("left.x", "left.y", "left.phi", "right.x"))
    with pytest.raises(GraspError, match="zeta: .*full column rank"):
        rolldrake.analyze(bad)
    with pytest.raises(GraspError, match="zeta: has 3 coordinates"):
        rolldrake.analyze(_with_zeta(g, ("left.x", "left.y", "left.phi")))


def test_batched_ranks_equal_one_by_one(rng):
    from rolldrake.analysis.rank import numerical_ranks

    mats = [rng.normal(size=(4, 7)), rng.normal(size=(6, 3)) @ rng.normal(size=(3, 5)), np.zeros((2, 2)) + 1.0]
    for batched, M in zip(numerical_ranks(*mats), mats):
        one = numerical_rank(M)
        assert batched.rank == one.rank
        assert np.isclose(batched.sigma_kept, one.sigma_kept)
        assert (batched.sigma_dropped is None) == (one.sigma_dropped is None)
        if one.sigma_dropped is not None:
            assert np.isclose(batched.sigma_dropped, one.sigma_dropped, atol=1e-12)


def test_structured_ranks_agree_with_direct_svds(rng, monkeypatch):
    """Large grasps take their ranks from the structure (rank [-D_L D_B] =
    c n + rank D_O, rank D_B = rank D_O + rank D_LB N): on random grasps, with
    the switch forced, every verdict and dimension equals the direct SVDs'."""
    import rolldrake
    from rolldrake.analysis import report

    keys = (
        "rank_D_B",
        "rank_DL_DB",
        "rank_D_O",
        "I_M",
        "I_I",
        "I_IO",
        "condition_1",
        "condition_2",
        "condition_3",
        "zeta",
        "margin",
    )
    for dim, m, loops in ((2, 3, 0), (2, 5, 1), (3, 3, 0), (2, 8, 0), (3, 4, 1)):
        g = random_grasp(rng, dim, m, loops=loops)
        direct = rolldrake.analyze(g).to_dict()
        monkeypatch.setattr(report, "STRUCTURED_ABOVE", 0)
        structured = rolldrake.analyze(g).to_dict()
        monkeypatch.setattr(report, "STRUCTURED_ABOVE", 40)
        assert {k: direct[k] for k in keys} == {k: structured[k] for k in keys}


def test_qr_kernel_equals_svd_kernel(rng):
    """The QR path of the large-grasp ranks gives the SVD's rank and kernel
    (same projector), and hands rank-deficient matrices to the SVD."""
    from rolldrake.analysis.rank import rank_and_null_space, rank_and_null_space_qr

    full = rng.normal(size=(6, 9))
    deficient = np.vstack([full[:4], full[0] + 2 * full[1]])  # rank 4 of 5 rows
    for M in (full, deficient):
        (rq, Nq), (rs, Ns) = rank_and_null_space_qr(M), rank_and_null_space(M)
        assert rq.rank == rs.rank and Nq.shape == Ns.shape
        assert np.allclose(Nq @ Nq.T, Ns @ Ns.T, atol=1e-10) and np.allclose(M @ Nq, 0, atol=1e-10)
    assert rank_and_null_space_qr(deficient)[0].sigma_dropped is not None  # decided by the SVD
