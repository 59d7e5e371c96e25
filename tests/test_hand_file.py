"""`rolldrake hand`: the exported SDF hand is the generated one to the bit
(same joints, limits, frames, inertias, pads, friction), `track --hand`
reads it back with the same run to the bit, and DIR/hand.html shows it in
Meshcat; bad input is one line, exit 2."""

import json

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from rolldrake.analysis.grasp import load_grasp
from rolldrake.cli import main
from rolldrake.simulation.plant.hand_file import hand_sdf
from rolldrake.simulation.runs.builders import add_plant_with_hand_and_objects, generated_designs
from rolldrake.simulation.scenario import Scenario

CASES = [("models/grasps/fig3c.yaml", 2), ("models/grasps/fig3c.yaml", 3), ("models/grasps/disc3.yaml", 2)]


def _plant(grasp_path, joints, hand=""):
    sc = Scenario(grasp=grasp_path)
    sc.generated_hand.joints, sc.hand = joints, hand
    return add_plant_with_hand_and_objects(DiagramBuilder(), sc, load_grasp(grasp_path))


def _export(tmp_path, grasp_path, joints):
    out = tmp_path / "hand"
    assert main(["hand", grasp_path, "--joints", str(joints), "--out", str(out)]) == 0
    assert (out / "hand.png").stat().st_size > 0
    return out / "hand.sdf"


@pytest.mark.parametrize("grasp_path,joints", CASES)
def test_exported_hand_is_the_generated_plant(tmp_path, grasp_path, joints):
    _compare_plants(_export(tmp_path, grasp_path, joints), grasp_path, joints)


@pytest.mark.parametrize("joints", [2, 3])
def test_other_finger_shapes_round_trip(tmp_path, monkeypatch, joints):
    """Fingers of other shapes than the search picks for disc3 (links turned 0.3 rad from the normal, a longer stem,
    the contact off the pad's middle) export to the same plant."""
    from rolldrake.simulation.plant import generated_hand as gh
    from rolldrake.simulation.plant.hand_design import finger_design

    grasp_path = "models/grasps/disc3.yaml"
    design = gh.design_hand

    def reshaped(grasp, gen, *a, **k):
        out = []
        for d, fc in zip(design(grasp, gen, *a, **k), grasp.finger_contacts):
            ob = grasp.objects[fc.object]
            P = ob.position + ob.radius * fc.direction
            r = ob.radius
            dev = [0.3] * (joints - 1)  # rad from the contact normal
            out.append(finger_design(d.name, P, -fc.direction, d.lengths, dev, 0.9 * r, 0.1 * r, 0.35 * r, r))
        return out

    monkeypatch.setattr(gh, "design_hand", reshaped)
    monkeypatch.setattr(gh, "_MEMO", {})  # not a hand remembered from another test
    sc = Scenario(grasp=grasp_path)
    sc.generated_hand = _gen(joints)
    designs = generated_designs(sc, load_grasp(grasp_path))  # through the patched design_hand
    assert all(np.isclose(d.contact, 0.1 * d.scale) and np.isclose(d.stem, 0.9 * d.scale) for d in designs)
    sdf = tmp_path / "hand.sdf"
    sdf.write_text(hand_sdf(designs, load_grasp(grasp_path), _gen(joints), Scenario().contact))
    _compare_plants(sdf, grasp_path, joints)


def _gen(joints):
    from rolldrake.simulation.plant.generated_hand import GeneratedHand

    return GeneratedHand(joints=joints)


def _pose(frame):
    return frame.GetFixedPoseInBodyFrame().GetAsMatrix34()


def _compare_plants(sdf, grasp_path, joints):
    """The plant from the file has the generated plant's joints, limits, joint
    frames, inertias, pads and friction, to the bit (the generated hand is
    built with the parser's arithmetic, `sdf_pose`)."""
    pa, sa, ha = _plant(grasp_path, joints)
    pb, sb, hb = _plant(grasp_path, joints, str(sdf))
    assert (pa.num_positions(), pa.num_velocities(), pa.num_actuators()) == (
        pb.num_positions(),
        pb.num_velocities(),
        pb.num_actuators(),
    )
    assert np.array_equal(ha.actuated_v, hb.actuated_v)
    ca, cb = pa.CreateDefaultContext(), pb.CreateDefaultContext()
    assert np.array_equal(pa.GetPositions(ca), pb.GetPositions(cb))  # exact: both default to zero joint angles
    ia, ib = sa.model_inspector(), sb.model_inspector()
    for fa, fb in zip(ha.fingers, hb.fingers):
        assert fa.joints == fb.joints and len(fa.joints) == joints
        assert np.array_equal(fa.q, fb.q) and np.array_equal(fa.v, fb.v)
        assert np.array_equal(fa.q_lower, fb.q_lower) and np.array_equal(fa.q_upper, fb.q_upper)  # exact: repr
        assert np.array_equal(fa.q_nominal, fb.q_nominal)  # exact: from the same limits
        assert np.array_equal(fa.base, fb.base) and np.array_equal(fa.links, fb.links)  # exact: the same frames
        assert fa.pad == fb.pad  # exact: the same pad box and pose
        inst_a, inst_b = fa.distal.model_instance(), fb.distal.model_instance()
        for k in range(joints):
            name = f"link{k + 1}"
            ja, jb = pa.GetJointByName(f"j{k + 1}", inst_a), pb.GetJointByName(f"j{k + 1}", inst_b)
            assert np.array_equal(
                _pose(ja.frame_on_parent()), _pose(jb.frame_on_parent())
            )  # exact: parser's arithmetic
            assert np.array_equal(_pose(ja.frame_on_child()), _pose(jb.frame_on_child()))  # exact: parser's arithmetic
            Ma = pa.GetBodyByName(name, inst_a).CalcSpatialInertiaInBodyFrame(ca).CopyToFullMatrix6()
            Mb = pb.GetBodyByName(name, inst_b).CalcSpatialInertiaInBodyFrame(cb).CopyToFullMatrix6()
            assert np.array_equal(Ma, Mb)  # exact: the inertia from the written moments, as the parser makes it
        (ga,) = pa.GetCollisionGeometriesForBody(fa.distal)
        (gb,) = pb.GetCollisionGeometriesForBody(fb.distal)
        sha, shb = ia.GetShape(ga), ib.GetShape(gb)
        assert (sha.width(), sha.depth(), sha.height()) == (shb.width(), shb.depth(), shb.height())  # exact: repr
        Xa, Xb = ia.GetPoseInFrame(ga).GetAsMatrix4(), ib.GetPoseInFrame(gb).GetAsMatrix4()
        assert np.array_equal(Xa, Xb)  # exact: parser's arithmetic
        pra, prb = ia.GetProximityProperties(ga), ib.GetProximityProperties(gb)
        fr = [p.GetProperty("material", "coulomb_friction") for p in (pra, prb)]
        assert (
            fr[0].dynamic_friction() == fr[1].dynamic_friction() and fr[0].static_friction() == fr[1].static_friction()
        )  # exact: repr
        for key in ("point_contact_stiffness", "hunt_crossley_dissipation"):
            assert pra.GetProperty("material", key) == prb.GetProperty("material", key)  # exact: repr
        # rigid hydroelastic in both (the compliance type's value has no Python binding)
        assert sorted(pra.GetGroupNames()) == sorted(prb.GetGroupNames())
        assert sorted(pra.GetPropertiesInGroup("hydroelastic")) == sorted(prb.GetPropertiesInGroup("hydroelastic"))


def _track_log(tmp_path, name, argv, extra):
    out = tmp_path / name
    assert main(["track", *argv, "--duration", "0.2", *extra, "--out", str(out)]) == 0
    return np.load(out / "log.npz"), json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize(
    "grasp_path,extra",
    [
        ("models/grasps/fig3c.yaml", ["--contact", "point", "--move", "left.x=0.001"]),
        ("models/grasps/disc3.yaml", ["--move", "disc.x=0.002"]),
    ],
)
def test_track_with_the_exported_hand_is_the_generated_run(tmp_path, grasp_path, extra):
    """0.2 s of a move (Fig. 3(c), point contact; disc3 with the scenario's
    contact): every logged array (states, torques, contact forces, internal
    forces) is the same with the generated hand and with its file. At t = 0
    the pads touch their discs at distance exactly 0, so a 1e-16 difference
    in a frame changes the first step's contact set: before the designed
    hand was built with the parser's arithmetic, disc3's final errors were
    3.0e-6 m apart (fixed-shape fingers, Fig. 3(c): 1.2e-5)."""
    sdf = _export(tmp_path, grasp_path, 2)
    gen, sg = _track_log(tmp_path, "gen", ["--grasp", grasp_path, "--joints", "2"], extra)
    exp, se = _track_log(tmp_path, "exp", ["--grasp", grasp_path, "--hand", str(sdf)], extra)
    assert sg["failure"] is None and se["failure"] is None
    assert len(gen["t"]) > 10 and gen.files == exp.files
    for k in gen.files:
        nan = gen[k].dtype.kind == "f"  # slip speed is NaN while a contact is open
        assert np.array_equal(gen[k], exp[k], equal_nan=nan), k  # exact: the same plant to the bit
    assert sg["final_error"] == se["final_error"]  # exact: the same plant to the bit
    for k, e in sg["final_error"].items():
        assert abs(e) < 1e-5, (k, e)  # the move is tracked: the design's test measured |error| < 1e-5 (m, rad)


@pytest.mark.parametrize(
    "argv,words",
    [
        (["models/grasps/nonexistent.yaml"], "nonexistent.yaml"),
        (["models/grasps/sphere3.yaml"], "spatial"),
        (["models/grasps/disc3.yaml", "--joints", "1"], "--joints"),
    ],
)
def test_bad_input_is_one_line(tmp_path, capsys, argv, words):
    assert main(["hand", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and words in err, err
    assert not (tmp_path / "o").exists()


def test_unwritable_out_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert main(["hand", "models/grasps/disc3.yaml", "--out", str(tmp_path / "file" / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write the outputs" in err, err


def test_no_hand_is_the_generators_one_line(tmp_path, capsys):
    grasp = tmp_path / "close.yaml"  # two contacts 10 deg apart on one disc: their pads overlap
    grasp.write_text(
        "dimension: 2\nfriction: 0.5\nobjects:\n  - {name: disc, radius: 0.1, mass: 1.0, position: [0.0, 0.0]}\n"
        "finger_contacts:\n  - {finger: f1, object: disc, angle_deg: 90}\n"
        "  - {finger: f2, object: disc, angle_deg: 100}\n  - {finger: f3, object: disc, angle_deg: 270}\n"
    )
    assert main(["hand", str(grasp), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "finger f" in err and "mm clearance" in err and "generated_hand" in err, err


def _meshcat_commands(html: str) -> list[dict]:
    """The msgpack commands a Meshcat StaticHtml page replays."""
    import base64
    import re

    import msgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [msgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_hand_html_shows_the_file_at_the_nominal_posture(tmp_path):
    """DIR/hand.html is a Meshcat page of the written file's hand with the
    discs: every finger's links are in it, each placed where the plant puts
    the body at the nominal posture."""
    grasp_path = "models/grasps/fig3c.yaml"
    sdf = _export(tmp_path, grasp_path, 2)
    html = (sdf.parent / "hand.html").read_text()
    assert len(html) > 10_000
    placed = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in _meshcat_commands(html)
        if c["type"] == "set_transform"
    }
    plant, _, hand = _plant(grasp_path, 2, str(sdf))
    ctx = plant.CreateDefaultContext()
    for f in hand.fingers:
        plant.SetPositions(ctx, f.distal.model_instance(), f.q_nominal)
    grasp = load_grasp(grasp_path)
    for name in ("left", "right"):
        assert f"/drake/visualizer/object/{name}/{name}" in placed
    for f in hand.fingers:
        for k in range(2):
            body = plant.GetBodyByName(f"link{k + 1}", f.distal.model_instance())
            X = placed[f"/drake/visualizer/hand/{f.name}/link{k + 1}"]
            # the page holds the poses as doubles; 1e-12 m covers the IK-free forward kinematics' round-off
            np.testing.assert_allclose(X, body.EvalPoseInWorld(ctx).GetAsMatrix4(), atol=1e-12)
    # the pads touch their discs at the nominal posture: each pad's line is one radius from its disc's centre
    for f, fc in zip(hand.fingers, grasp.finger_contacts):
        X = placed[f"/drake/visualizer/hand/{f.name}/link2"]
        ob = grasp.objects[fc.object]
        centre = np.r_[ob.position, 0.0]
        # 1e-9 m: the nominal angles (the middle of the limits) are the design's to round-off
        assert abs(X[:3, 1] @ (centre - X[:3, 3]) - ob.radius) < 1e-9  # the pad normal +y points at the disc
