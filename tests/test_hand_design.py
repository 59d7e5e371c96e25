"""Hand design by optimisation (docs/decisions/hand-design.md): hands for
grasps the fixed shape refused, the design's requirements over the default
envelope on a few of the hand-design set's grasps (tests/grasp_set.py),
pads tangent at the contacts, a short tracking run, and the one-line refusal."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_set import set_grasp

from rolldrake.analysis.grasp import grasp_from_dict
from rolldrake.simulation.plant.generated_hand import GeneratedHand, envelope_motion, hand_measures
from rolldrake.simulation.runs.builders import generated_designs
from rolldrake.simulation.runs.tracking import initial_plant_state, make_tracking_diagram, simulate_tracking
from rolldrake.simulation.scenario import Move, Scenario, ScenarioError

#: Pads tangent at their contacts at the start: the inverse kinematics converges to 1e-12; 1e-9 leaves room.
TANGENT_TOL = 1e-9


def _two_discs(angles_big=(225.0, 135.0), angles_small=(45.0, -45.0)):
    """Discs of 8 and 6 cm, touching, two fingers on each (Fig. 3(c)'s pattern)."""
    fingers = [{"finger": f"f{k + 1}", "object": "big", "angle_deg": a} for k, a in enumerate(angles_big)]
    k0 = len(fingers) + 1
    fingers += [{"finger": f"f{k + k0}", "object": "small", "angle_deg": a} for k, a in enumerate(angles_small)]
    return grasp_from_dict(
        {
            "dimension": 2,
            "friction": 0.5,
            "objects": [
                {"name": "big", "radius": 0.08, "mass": 0.5, "position": [-0.08, 0.0]},
                {"name": "small", "radius": 0.06, "mass": 0.3, "position": [0.06, 0.0]},
            ],
            "finger_contacts": fingers,
            "object_contacts": [["big", "small"]],
        },
        source="two_discs",
    )


def _scenario(grasp, joints, **kw) -> Scenario:
    sc = Scenario(generated_hand=GeneratedHand(joints=joints), **kw)
    sc.grasp_object = grasp
    return sc


def _check_design(grasp, joints):
    """Found; over the envelope clearance and sigma_min(J_F)/reach meet the requirements; pads tangent at the start."""
    sc = _scenario(grasp, joints)
    designs = generated_designs(sc, grasp)
    ts = make_tracking_diagram(sc, None)
    gen = sc.generated_hand
    m = hand_measures(designs, grasp, gen, envelope_motion(grasp, gen, ts.zeta, ts.zeta_nominal, ts.report.motion.B))
    assert m["follows_motion"]
    assert m["min_clearance_mm"] >= m["clearance_required_mm"], m
    assert m["min_sigma_over_reach"] >= gen.min_sigma, m
    assert m["max_joint_travel_deg"] <= 45.0, m  # half the +-90 deg span
    x0 = initial_plant_state(ts, sc)
    q = x0[: ts.plant.num_positions()]
    for f, fc in zip(ts.hand.fingers, grasp.finger_contacts):
        ob = grasp.objects[fc.object]
        res = f.pad_residual(q[f.q], ob.position + ob.radius * fc.direction, -fc.direction)
        assert np.abs(res).max() < TANGENT_TOL, (f.name, res)
    return m


@pytest.mark.parametrize("joints", [2, 3])
def test_two_unequal_discs_get_a_hand(joints):
    """Refused by the fixed shape with 2 and 3 joints ("finger f1: no collision-free placement")."""
    _check_design(_two_discs(), joints)


def test_contacts_35_degrees_apart_on_one_disc_both_get_fingers():
    """35 deg apart (the set's least spacing) on the 8 cm disc, with a third finger below. Refused
    before the pads were sized from a 0.05-radius margin and the stems reached 1.5 radii (measured then:
    f1 came within 0.87 mm of f2, 3 mm needed); 20 deg apart now get fingers too, 10 deg do not (below)."""
    m = _check_design(_two_discs(angles_big=(197.5, 162.5, 270.0)), 2)
    assert m["min_clearance_mm"] > 0.0


@pytest.mark.parametrize("name", ["set02", "set23"])
def test_hand_set_grasps_get_hands_meeting_the_requirements(name):
    grasp, joints = set_grasp(name)
    _check_design(grasp, joints)


def test_a_short_tracking_run_on_a_set_grasp():
    """set00's first move (+2 mm of its first zeta component) tracks."""
    grasp, joints = set_grasp("set00")
    sc = _scenario(grasp, joints, duration=0.3)
    zeta = make_tracking_diagram(sc, None).zeta
    sc.moves = [Move(zeta[0], 0.002, 0.05, 0.25)]
    r = simulate_tracking(make_tracking_diagram(sc, None), sc, progress=False)
    assert r.failure is None
    err = np.abs(r.log["zeta"] - r.log["zeta_d"])
    assert err[:, 0].max() < 2e-4  # a tenth of the move (measured well below: see docs/data/hand_set.json)


def test_no_hand_is_one_line_naming_the_finger_and_what_blocks_it():
    """Two contacts 10 deg apart on one disc: their pads would overlap."""
    grasp = _two_discs(angles_big=(200.0, 190.0, 270.0))
    with pytest.raises(ScenarioError) as e:
        generated_designs(_scenario(grasp, 2), grasp)
    msg = str(e.value)
    assert "\n" not in msg and "generated_hand: finger f" in msg and "mm clearance" in msg, msg
