"""The compiled planar dynamics (planar_dynamics.py) against the plant's own
CalcMassMatrix, CalcBiasTerm and CalcGravityGeneralizedForces, for every kind
of hand the controller drives, and the construction check refusing plants the
model does not cover."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from conftest import GRASPS, chain_grasp_dict
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import FixedOffsetFrame, PlanarJoint, RevoluteJoint, RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from rolldrake.simulation.numerics.planar_dynamics import PlanarDynamics, extract_groups, random_states, relative_error
from rolldrake.simulation.plant.generated_hand import GeneratedHand
from rolldrake.simulation.plant.hand import DiscObject, Hand, HandError, describe_finger
from rolldrake.simulation.runs.builders import add_plant_with_hand_and_objects, load_run_grasp
from rolldrake.simulation.runs.experiment import load_experiment
from rolldrake.simulation.scenario import Move, Scenario, load_scenario
from rolldrake.simulation.systems.velocity_servo import set_servo_gains

RTOL = 1e-10


def scenario_plant(sc, customize=None):
    grasp, _ = load_run_grasp(sc)
    plant, _, hand = add_plant_with_hand_and_objects(DiagramBuilder(), sc, grasp, customize)
    return plant, hand


def assert_agrees(plant, hand, seed=0):
    """At random states (angles within the limits; v of 1 and of 100 per
    second), all three terms equal the plant's to RTOL."""
    dyn = PlanarDynamics(plant, hand)
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(seed)
    for v_scale in (1.0, 100.0):
        for x in random_states(plant, hand, rng, 4, v_scale):
            for f in hand.fingers:
                assert np.all(x[f.q] >= f.q_lower) and np.all(x[f.q] <= f.q_upper)
            plant.SetPositionsAndVelocities(ctx, x)
            M, Cv, tau_g = plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx), plant.CalcGravityGeneralizedForces(ctx)
            got = dyn(x)
            assert got[0].shape == M.shape and got[1].shape == Cv.shape == got[2].shape
            for name, a, b in zip(("M", "Cv", "tau_g"), got, (M, Cv, tau_g)):
                assert relative_error(a, b, M) < RTOL, (name, v_scale, np.abs(a - b).max())
            # unscaled too: every entry to RTOL of the term's largest
            assert np.allclose(got[0], M, rtol=0, atol=RTOL * np.abs(M).max())
            assert np.allclose(got[1], Cv, rtol=0, atol=RTOL * np.abs(Cv).max())
    return dyn


def chain_scenario(tmp_path, m):
    p = tmp_path / f"chain{m}.yaml"
    p.write_text(yaml.safe_dump(chain_grasp_dict(m)))
    return Scenario(grasp=str(p), moves=[Move("d0.y", 0.0)])


def test_fig6_sdf_hand():
    plant, hand = scenario_plant(load_scenario())
    assert_agrees(plant, hand)


@pytest.mark.parametrize("joints", [2, 3])
def test_fig3c_generated_hands(joints):
    plant, hand = scenario_plant(
        Scenario(grasp=str(GRASPS / "fig3c.yaml"), generated_hand=GeneratedHand(joints=joints))
    )
    assert {f.s for f in hand.fingers} == {joints}
    assert_agrees(plant, hand)


def test_disc3_and_chain_of_three(tmp_path):
    for sc in (Scenario(grasp=str(GRASPS / "disc3.yaml")), chain_scenario(tmp_path, 3)):
        plant, hand = scenario_plant(sc)
        assert_agrees(plant, hand)


def test_section_ix_hand():
    sc = load_experiment()
    plant, hand = scenario_plant(sc, customize=lambda p: set_servo_gains(p, sc.servo.kp, sc.servo.kd))
    assert {f.s for f in hand.fingers} == {3}
    assert_agrees(plant, hand)


def test_gravity_with_an_x_component():
    sc = dataclasses.replace(load_scenario(), gravity=[3.0, -9.81, 0.0])
    plant, hand = scenario_plant(sc)
    dyn = assert_agrees(plant, hand)
    assert np.allclose(dyn.groups.g, [3.0, -9.81])
    # a disc's tau_g is its weight m g_xy (x and y) whatever the posture
    x = random_states(plant, hand, np.random.default_rng(1), 1, 1.0)[0]
    o = hand.objects[0]
    assert np.allclose(dyn(x)[2][o.v : o.v + 3], [3.0 * o.mass, -9.81 * o.mass, 0.0], atol=1e-12)


def offset_plant(rotor=False, extra=False, no_gravity=False):
    """A plant built with the API whose frames have arbitrary offsets: a
    three-joint finger on a base welded at a turned pose, joint frames off
    the body frames, off-axis centres of mass with products of inertia, a
    body welded to link 1; a disc whose PlanarJoint frames are off the world
    and the body frame; gravity with x and z components."""
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlantSceneGraph(builder, 0.0)
    plant.mutable_gravity_field().set_gravity_vector([2.0, -9.81, 1.5])

    def X(x, y, a, z=0.0):
        return RigidTransform(RotationMatrix.MakeZRotation(a), [x, y, z])

    def inertia(m, c, I=(2e-5, 3e-5, 4e-5, 1e-6, 2e-6, -1e-6)):
        return SpatialInertia.MakeFromCentralInertia(m, np.array(c, float), RotationalInertia(*I))

    f = plant.AddModelInstance("f0")
    base = plant.AddRigidBody("base", f, inertia(0.5, [0, 0, 0]))
    plant.WeldFrames(plant.world_frame(), base.body_frame(), X(0.3, -0.2, 0.7, 0.05))
    parent = base
    for k, (m, c) in enumerate(
        [(0.03, [0.04, 0.01, 0.002]), (0.02, [0.05, -0.008, 0.0]), (0.015, [0.03, 0.004, -0.01])]
    ):
        body = plant.AddRigidBody(f"link{k}", f, inertia(m, c))
        F = plant.AddFrame(
            FixedOffsetFrame(f"F{k}", parent.body_frame(), X(0.11 if k else 0.02, 0.01 * k, 0.3 - 0.2 * k, 0.003 * k))
        )
        Mf = plant.AddFrame(FixedOffsetFrame(f"M{k}", body.body_frame(), X(-0.01, 0.005 * k, -0.4 + 0.1 * k)))
        j = plant.AddJoint(RevoluteJoint(f"j{k}", F, Mf, [0, 0, 1]))
        j.set_position_limits([-1.5], [1.2])
        a = plant.AddJointActuator(f"a{k}", j)
        if rotor:
            a.set_default_rotor_inertia(1e-5)
            a.set_default_gear_ratio(20.0)
        if k == 0:
            w = plant.AddRigidBody("weight", f, inertia(0.05, [0.01, 0.02, 0.03]))
            plant.WeldFrames(body.body_frame(), w.body_frame(), X(0.06, -0.02, 1.1, 0.01))
        parent = body
    plant.RegisterCollisionGeometry(parent, X(0.05, -0.01, 0.0), Box(0.1, 0.02, 0.02), "pad", CoulombFriction(0.5, 0.5))
    o = plant.AddModelInstance("o0")
    disc = plant.AddRigidBody("disc", o, inertia(1.2, [0.01, -0.02, 0.0], (3e-3, 3e-3, 5e-3, 0, 0, 0)))
    Fo = plant.AddFrame(FixedOffsetFrame("Fo", plant.world_frame(), X(0.1, 0.2, -0.5, 0.02)))
    Mo = plant.AddFrame(FixedOffsetFrame("Mo", disc.body_frame(), X(0.03, 0.01, 0.9)))
    dj = plant.AddJoint(PlanarJoint("o0_planar", Fo, Mo))
    if extra:
        e = plant.AddRigidBody("loose", plant.AddModelInstance("loose"), inertia(0.3, [0, 0, 0]))
        plant.AddJoint(PlanarJoint("loose_planar", plant.world_frame(), e.body_frame()))
    if no_gravity:
        plant.mutable_gravity_field().set_enabled(o, False)
    plant.Finalize()
    finger = describe_finger(plant, sg, "f0")
    B = plant.MakeActuationMatrix()
    hand = Hand(
        fingers=(finger,),
        objects=(DiscObject("o0", disc, dj.position_start(), dj.velocity_start(), 0.1, 1.2),),
        actuated_v=np.array([int(np.flatnonzero(B[:, a])[0]) for a in range(B.shape[1])], np.int64),
    )
    return plant, hand


def test_frames_with_arbitrary_offsets_and_welded_bodies():
    plant, hand = offset_plant()
    dyn = assert_agrees(plant, hand)
    # the welded weight is part of link 0's group
    assert dyn.groups.mass[0] == pytest.approx(0.03 + 0.05)


def test_gravity_disabled_on_a_model_instance():
    plant, hand = offset_plant(no_gravity=True)
    dyn = assert_agrees(plant, hand)
    assert dyn.groups.mass_g[-1] == 0.0 and dyn.groups.mass[-1] == pytest.approx(1.2)


def test_the_check_refuses_rotor_inertia():
    plant, hand = offset_plant(rotor=True)
    with pytest.raises(HandError, match=r"^hand .*CalcMassMatrix"):
        PlanarDynamics(plant, hand)


def test_the_check_refuses_a_joint_outside_the_model():
    plant, hand = offset_plant(extra=True)
    with pytest.raises(HandError, match=r"joint loose_planar .*neither a finger joint"):
        PlanarDynamics(plant, hand)


@pytest.mark.parametrize(
    "field, term",
    [
        ("mass", "CalcMassMatrix"),
        ("I_c", "CalcMassMatrix"),
        ("com", "CalcMassMatrix"),
        ("mass_g", "CalcGravityGeneralizedForces"),
        ("X_PF", "CalcMassMatrix"),
    ],
)
def test_the_check_refuses_a_wrong_model(field, term):
    plant, hand = offset_plant()
    groups = extract_groups(plant, hand, "offset")
    bad = getattr(groups, field).copy()
    bad[1] *= 1.0 + 1e-6
    with pytest.raises(HandError, match=rf"^hand offset: .*{term}") as e:
        PlanarDynamics(plant, hand, name="offset", groups=dataclasses.replace(groups, **{field: bad}))
    assert "\n" not in str(e.value)


def test_drop_in_for_the_controller_gives_the_same_torque():
    """RollingController computes the same eq. 25 torque at a state of the
    Fig. 6 run with its _dynamics from PlanarDynamics as with the plant's
    three calls (before and after controller.py switches to it)."""
    from rolldrake.simulation.numerics.planar_dynamics import PlantDynamics
    from rolldrake.simulation.runs.tracking import make_simulator, make_tracking_diagram

    sc = load_scenario()
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    sim.AdvanceTo(0.02)
    c, plant = ts.controller, ts.plant
    ctx = c.GetMyContextFromRoot(sim.get_context())
    x = c.state_input.Eval(ctx)
    c._dynamics = PlantDynamics(plant)  # the plant's three calls on a scratch Context
    want_dyn, want_tau = c._dynamics(x), c.tau(ctx).copy()
    assert np.array_equal(c._dynamics.stacked(x), np.vstack(want_dyn))  # the kernels' dyn = [M; C v; tau_g]
    c._dynamics = PlanarDynamics(plant, ts.hand)
    assert np.array_equal(c._dynamics.stacked(x), np.vstack(c._dynamics(x)))
    for a, b in zip(c._dynamics(x), want_dyn):
        assert relative_error(a, b, want_dyn[0]) < RTOL
    tau = c.tau(ctx)
    assert np.abs(want_tau).max() > 1e-3
    assert np.allclose(tau, want_tau, rtol=0, atol=1e-9 * np.abs(want_tau).max())


@pytest.mark.parametrize("kind", ["rotor", "extra"])
def test_make_dynamics_uses_the_plants_calls_where_the_model_does_not_reach(kind):
    """Rotor inertia or a joint outside the fingers and discs: the controller
    gets the plant's own M, C v, tau_g (the hand still runs), with the reason."""
    from rolldrake.simulation.numerics.planar_dynamics import PlantDynamics, make_dynamics

    plant, hand = offset_plant(**{kind: True})
    dyn = make_dynamics(plant, hand)
    assert isinstance(dyn, PlantDynamics) and "hand" in dyn.reason
    ctx = plant.CreateDefaultContext()
    for x in random_states(plant, hand, np.random.default_rng(1), 2, 3.0):
        plant.SetPositionsAndVelocities(ctx, x)
        want = (plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx), plant.CalcGravityGeneralizedForces(ctx))
        for a, b in zip(dyn(x), want):
            assert np.array_equal(a, b)
    plant, hand = offset_plant()
    assert isinstance(make_dynamics(plant, hand), PlanarDynamics)


def test_the_controller_refuses_a_squeeze_without_a_period():
    from rolldrake.simulation.runs.builders import add_plant_with_hand_and_objects, load_run_grasp
    from rolldrake.simulation.systems.controller import RollingController

    sc = load_scenario()
    grasp, _ = load_run_grasp(sc)
    plant, _, hand = add_plant_with_hand_and_objects(DiagramBuilder(), sc, grasp)
    sc.internal_force.period = 0.0
    with pytest.raises(ValueError, match=r"^internal_force.period: the squeeze QP needs a period > 0, got 0.0$"):
        RollingController(plant, hand, grasp, [1.0] * 4, [1.0] * 4, sc.internal_force, None, 0.0)
