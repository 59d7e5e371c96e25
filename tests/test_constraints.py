"""Constraint matrices against hand-derived entries and the Fig. 9 structure."""

import numpy as np
from conftest import GRASPS

import rolldrake
from rolldrake.analysis.constraints import constraint_matrices, contact_block, skew


def test_planar_block_is_section_viii_a():
    assert np.array_equal(contact_block(np.array([0.3, -0.2])), [[1, 0, 0.2], [0, 1, 0.3]])


def test_planar_block_gives_contact_point_velocity():
    # velocity of the material point at r: v + omega x r
    rng = np.random.default_rng(1)
    r, v, w = rng.normal(size=2), rng.normal(size=2), rng.normal()
    expected = v + w * np.array([-r[1], r[0]])
    assert np.allclose(contact_block(r) @ np.r_[v, w], expected)


def test_spatial_block_velocity_and_normal_rotation():
    rng = np.random.default_rng(2)
    r, v, w = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    D = contact_block(r, n)
    assert D.shape == (4, 6)
    assert np.allclose(D @ np.r_[v, w], np.r_[v + np.cross(w, r), n @ w])
    # duality (eq. 13): D^T [f; tau_n] is the wrench [f; r x f + tau_n n]
    f, tn = rng.normal(size=3), rng.normal()
    assert np.allclose(D.T @ np.r_[f, tn], np.r_[f, np.cross(r, f) + tn * n])
    assert np.allclose(skew(r) @ w, np.cross(r, w))


def test_fig3c_rows_by_hand():
    g = rolldrake.load_grasp(GRASPS / "fig3c.yaml")
    cm = constraint_matrices(g)
    s = 0.1 / np.sqrt(2)
    # finger 1 at 225 deg on the left disc: r = (-s, -s) -> [[1, 0, s], [0, 1, -s]]
    assert np.allclose(cm.D_LB[0:2, 0:3], [[1, 0, s], [0, 1, -s]])
    assert np.allclose(cm.D_LB[0:2, 3:6], 0)
    # finger 4 at -45 deg on the right disc: r = (s, -s)
    assert np.allclose(cm.D_LB[6:8, 3:6], [[1, 0, s], [0, 1, s]])
    # object contact: left sees r = (0.1, 0), right sees r = (-0.1, 0)
    assert np.allclose(cm.D_O, [[1, 0, 0, -1, 0, 0], [0, 1, 0.1, 0, -1, 0.1]])
    assert np.allclose(cm.D_L, np.vstack([np.eye(8), np.zeros((2, 8))]))


def test_fig9_block_structure():
    """Appendix I: D_LB = [D_B11 0 0; 0 0 D_B32], D_O = [D_O11 -D_O21 0; 0 D_O22 -D_O32; D_O13 0 -D_O33]."""
    g = rolldrake.load_grasp(GRASPS / "fig9.yaml")
    cm = constraint_matrices(g)
    assert cm.D_LB.shape == (4, 9) and cm.D_O.shape == (6, 9)

    def blk(M, row, col):
        return M[2 * row : 2 * row + 2, 3 * col : 3 * col + 3]

    zero = [(0, 1), (0, 2), (1, 0), (1, 1)]
    for row, col in zero:
        assert np.allclose(blk(cm.D_LB, row, col), 0)
    assert np.allclose(blk(cm.D_LB, 0, 0), contact_block(g.finger_contact_point(0)))
    assert np.allclose(blk(cm.D_LB, 1, 2), contact_block(g.finger_contact_point(1)))
    pattern = {0: (0, 1), 1: (1, 2), 2: (0, 2)}  # contact t -> (i, l)
    for t, (i, l) in pattern.items():
        r_i, r_l, _ = g.object_contact_points(t)
        assert np.allclose(blk(cm.D_O, t, i), contact_block(r_i))
        assert np.allclose(blk(cm.D_O, t, l), -contact_block(r_l))
        other = ({0, 1, 2} - {i, l}).pop()
        assert np.allclose(blk(cm.D_O, t, other), 0)
    # each object's own contact point is on its rim, facing the other object
    for t, (i, l) in pattern.items():
        r_i, r_l, n = g.object_contact_points(t)
        ci, cl = g.objects[i].position, g.objects[l].position
        assert np.allclose(ci + r_i, cl + r_l)
        assert np.isclose(np.linalg.norm(r_i), 0.1)
