"""`rolldrake analyze`: table, JSON lines, and one-line errors for bad input."""

import json
import subprocess
import sys

import pytest
import yaml
from conftest import GRASPS, ROOT

KEYS = {
    "file",
    "size_D_B",
    "rank_D_B",
    "size_DL_DB",
    "rank_DL_DB",
    "I_M",
    "I_I",
    "I_IO",
    "condition_1",
    "condition_2",
    "condition_3",
    "margin",
}


def run(*args):
    return subprocess.run([sys.executable, "-m", "rolldrake", *args], capture_output=True, text=True, cwd=ROOT)


def test_json_lines_and_python_call_agree():
    import rolldrake

    files = [str(GRASPS / f"fig3{c}.yaml") for c in "abcd"]
    out = run("analyze", *files, "--json")
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert [r["file"] for r in rows] == files
    for row, f in zip(rows, files):
        assert KEYS <= set(row)
        assert row == json.loads(json.dumps(rolldrake.analyze(rolldrake.load_grasp(f)).to_dict()))
    assert rows[3]["condition_3"] is None and rows[2]["condition_3"] is True


def test_table_output():
    out = run("analyze", str(GRASPS / "fig3c.yaml"))
    assert out.returncode == 0
    assert "I_M" in out.stdout.splitlines()[0]
    assert out.stdout.splitlines()[2].split()[1:4] == ["10x6", "6", "10x14"]


def base():
    return yaml.safe_load((GRASPS / "fig3a.yaml").read_text())


def set_in(d, path, value):
    *head, last = path
    for k in head:
        d = d[k]
    if value is DELETE:
        del d[last]
    else:
        d[last] = value


DELETE = object()

BAD = [
    ("missing field", ["friction"], DELETE, "friction: missing field"),
    ("unknown field", ["colour"], "red", "colour: unknown field"),
    (
        "unknown object",
        ["finger_contacts", 0, "object"],
        "middle",
        "finger_contacts[0].object: unknown object 'middle'",
    ),
    (
        "pair twice",
        ["object_contacts"],
        [["left", "right"], ["right", "left"]],
        "object_contacts[1]: pair 'right', 'left' is listed twice",
    ),
    ("zero radius", ["objects", 0, "radius"], 0.0, "objects[0].radius: must be positive"),
    ("negative mass", ["objects", 1, "mass"], -1.0, "objects[1].mass: must be positive"),
    ("overlap", ["objects", 1, "position"], [0.05, 0.0], "objects[1].position: objects 'left' and 'right' overlap"),
    (
        "not touching",
        ["objects", 1, "position"],
        [0.2, 0.0],
        "object_contacts[0]: objects 'left' and 'right' do not touch",
    ),
    ("nan", ["objects", 0, "position"], [float("nan"), 0.0], "objects[0].position[0]: must be finite"),
    ("inf", ["friction"], float("inf"), "friction: must be finite"),
    ("wrong length", ["objects", 0, "position"], [-0.1, 0.0, 0.0], "objects[0].position: expected 2 components, got 3"),
    ("dimension", ["dimension"], 4, "dimension: must be 2 (planar) or 3 (spatial)"),
    ("string number", ["objects", 0, "mass"], "heavy", "objects[0].mass: expected a number"),
    ("zeta coordinate", ["zeta"], ["left.x", "left.q"], "zeta[1]: unknown coordinate 'q'"),
    (
        "zeta dependent",
        ["zeta"],
        ["left.x", "left.y", "left.phi", "right.x"],
        "zeta: [-D_L D_B; E_L E_B] is not full column rank",
    ),
]


@pytest.mark.parametrize("label,path,value,message", BAD, ids=[b[0] for b in BAD])
def test_bad_input_one_line_error_and_others_still_analysed(tmp_path, label, path, value, message):
    d = base()
    set_in(d, path, value)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(d))
    good = str(GRASPS / "fig3c.yaml")
    out = run("analyze", good, str(bad), good, "--json")
    assert out.returncode == 2
    err = out.stderr.strip().splitlines()
    assert len(err) == 1, out.stderr
    assert err[0].startswith(f"error: {bad}: ")
    assert message in err[0]
    assert "Traceback" not in out.stderr
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert [r["file"] for r in rows] == [good, good]


def test_unreadable_and_invalid_yaml(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("dimension: [2\n")
    out = run("analyze", str(tmp_path / "missing.yaml"), str(broken))
    assert out.returncode == 2
    err = out.stderr.strip().splitlines()
    assert len(err) == 2
    assert "missing.yaml: (file): cannot read file" in err[0]
    assert "broken.yaml: dimension: invalid YAML at line" in err[1]


@pytest.mark.parametrize(
    "argv,says",
    [
        (["track", "--duration", "abc"], "error: rolldrake track: argument --duration: invalid float value: 'abc'"),
        (["track", "--contact", "foo"], "error: rolldrake track: argument --contact: invalid choice: 'foo'"),
        (["analyze", "--bogus", "x.yaml"], "error: rolldrake: unrecognized arguments: --bogus"),
        (["nosuch"], "error: rolldrake: argument command: invalid choice: 'nosuch'"),
    ],
)
def test_bad_flags_are_one_line_exit_2(argv, says, capsys):
    from rolldrake.cli import main

    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and len(err.strip().splitlines()) == 1 and err.startswith(says), err


@pytest.mark.parametrize(
    "argv,says",
    [
        (["--duration", "0"], "error: --duration: must be > 0 and <= 100000 s, got 0"),
        (["--duration", "inf"], "error: --duration: must be > 0 and <= 100000 s, got inf"),
        (["--joints", "1"], "error: --joints: must be >= 2 and <= 10, got 1"),
        (["--hand", "nofile.sdf"], "error: --hand: nofile.sdf: (file): cannot read file"),
        (["--grasp", "nofile.yaml"], "error: --grasp: nofile.yaml: (file): cannot read file"),
    ],
)
def test_bad_flag_values_are_named_by_the_flag(argv, says, capsys, tmp_path, monkeypatch):
    """A bad flag value names the flag, not the scenario file it overrides."""
    from rolldrake.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["track", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith(says), err


def test_flags_are_named_in_errors_found_later(capsys, tmp_path):
    """A grasp given by --grasp that fails a condition, a --hand file Drake
    cannot parse, a --move out of range: each error names the flag."""
    from rolldrake.cli import main

    bad_hand = tmp_path / "hand.yaml"
    bad_hand.write_text("a: 1\n")
    for argv, says in (
        (["--grasp", str(ROOT / "models/grasps/fig3a.yaml")], "error: --grasp: "),
        (["--hand", str(bad_hand)], f"error: --hand: The file '{bad_hand}' is not a recognized type"),
        (["--move", "left.x=1e9"], "error: --move left.x=1e9: must be >= -10 and <= 10, got 1e+09"),
    ):
        assert main(["track", *argv, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and err.startswith(says), err


def test_zeta_dot_state_is_reported_and_rest_table_unchanged():
    f = str(GRASPS / "fig3c.yaml")
    rest = run("analyze", f)
    out = run("analyze", f, "--zeta-dot", "left.phi=3", "--zeta-dot", "right.y=0.3")
    assert rest.returncode == 0 and out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[:3] == rest.stdout.splitlines()[:3]  # Table I's row: the same cells
    assert "evaluated at" not in rest.stdout
    assert f"{f}: Condition 3 evaluated at zeta-dot left.phi +3 rad/s, right.y +0.3 m/s" in out.stdout
    js = json.loads(run("analyze", f, "--json", "--zeta-dot", "left.phi=3").stdout)
    assert js["state"] == {"zeta_dot": {"left.phi": 3.0}}
    assert json.loads(run("analyze", f, "--json").stdout)["state"] == "rest"


@pytest.mark.parametrize(
    "arg,message",
    [
        ("left.phi", "error: --zeta-dot: expected NAME=VALUE (e.g. left.phi=3), got 'left.phi'"),
        ("left.phi=abc", "error: --zeta-dot: left.phi: expected a number, got 'abc'"),
        ("left.phi=1e9", "--zeta-dot.left.phi: must be within +-10000, got 1e+09"),
        ("right.x=1", "--zeta-dot.right.x: not a coordinate of zeta (left.x, left.y, left.phi, right.y)"),
    ],
)
def test_bad_zeta_dot_is_one_line_exit_2(arg, message):
    out = run("analyze", str(GRASPS / "fig3c.yaml"), "--zeta-dot", arg)
    assert out.returncode == 2
    assert len(out.stderr.splitlines()) == 1 and message in out.stderr
