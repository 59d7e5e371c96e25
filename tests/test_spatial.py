"""Spatial (soft-finger) grasps with hand-derived dimensions."""

from conftest import GRASPS

import rolldrake


def test_one_sphere_three_fingers():
    # m = 1, n = 3, r = 0: D_B = D_LB is 12 x 6; three non-collinear points fix a
    # rigid body, so rank 6; I_M = 6m - 0 = 6; I_I = 4n - 6 = 6.
    r = rolldrake.analyze(rolldrake.load_grasp(GRASPS / "sphere3.yaml"))
    assert r.size_D_B == (12, 6) and r.rank_D_B.rank == 6
    assert r.size_DL_DB == (12, 18) and r.rank_DL_DB.rank == 12
    assert (r.I_M, r.I_I, r.I_IO) == (6, 6, 0)
    assert r.condition_1 and r.condition_2
    # with three fingers pressing in below the equator, every direction is reachable
    assert r.condition_3 is True
    assert r.condition_3_result.margin > 0


def test_two_touching_spheres_two_fingers_each():
    # m = 2, n = 4, r = 1: D_O is 4 x 12 of rank 4, so I_M = 12 - 4 = 8;
    # D_B is 20 x 12 of rank 12, so I_I = 20 - 12 = 8 and I_IO = 4 - 4 = 0;
    # rank [-D_L D_B] = 4n + rank D_O = 20.
    r = rolldrake.analyze(rolldrake.load_grasp(GRASPS / "spheres2x2.yaml"))
    assert r.size_D_B == (20, 12) and r.rank_D_B.rank == 12
    assert r.size_DL_DB == (20, 28) and r.rank_DL_DB.rank == 20
    assert (r.I_M, r.I_I, r.I_IO) == (8, 8, 0)
    assert r.condition_1 and r.condition_2
    assert r.condition_3 is True


def test_sphere_pinched_by_two_soft_fingers():
    # two antipodal soft fingers: 8 rows; the two contact-point velocities fix
    # the sphere except the spin about the x axis, which the normal-rotation
    # rows fix, so rank D_B = 6 and I_I = 8 - 6 = 2 (squeeze along x and
    # opposite moments about the normal). Friction plus torsion then produce
    # every acceleration from a squeeze: Condition 3 holds.
    from rolldrake.analysis.grasp import grasp_from_dict

    data = {
        "dimension": 3,
        "friction": 0.5,
        "objects": [{"name": "ball", "radius": 0.05, "mass": 0.5, "position": [0, 0, 0]}],
        "finger_contacts": [
            {"finger": "f1", "object": "ball", "direction": [1, 0, 0]},
            {"finger": "f2", "object": "ball", "direction": [-1, 0, 0]},
        ],
    }
    r = rolldrake.analyze(grasp_from_dict(data))
    assert (r.I_M, r.rank_D_B.rank, r.I_I) == (6, 6, 2)
    assert r.condition_3 is True
    # without torsional friction the spin about x cannot be driven
    data["patch_radius"] = 0.0
    r0 = rolldrake.analyze(grasp_from_dict(data))
    assert r0.condition_3 is False
