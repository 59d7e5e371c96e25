"""Table I of the paper, cell by cell, from the grasp files of Fig. 3."""

import pytest
from conftest import GRASPS

import rolldrake

# (size D_B, rank D_B, size [-D_L D_B], rank [-D_L D_B], I_M, I_I, I_IO, C1, C2, C3)
TABLE_I = {
    "a": ((6, 6), 6, (6, 10), 6, 4, 0, 0, True, True, False),
    "b": ((6, 6), 5, (6, 10), 6, 4, 1, 0, False, True, False),
    "c": ((10, 6), 6, (10, 14), 10, 4, 4, 0, True, True, True),
    "d": ((18, 12), 12, (18, 20), 17, 3, 6, 1, True, False, None),  # Cond. 3 not judged
}


@pytest.mark.parametrize("case", sorted(TABLE_I))
def test_table1_row(case):
    r = rolldrake.analyze(rolldrake.load_grasp(GRASPS / f"fig3{case}.yaml"))
    got = (
        r.size_D_B,
        r.rank_D_B.rank,
        r.size_DL_DB,
        r.rank_DL_DB.rank,
        r.I_M,
        r.I_I,
        r.I_IO,
        r.condition_1,
        r.condition_2,
        r.condition_3,
    )
    names = ("size D_B", "rank D_B", "size [-D_L D_B]", "rank [-D_L D_B]", "I_M", "I_I", "I_IO", "C1", "C2", "C3")
    for name, g, want in zip(names, got, TABLE_I[case]):
        assert g == want, f"Table I ({case}) {name}: got {g}, paper {want}"


def test_table1_script_prints_every_row():
    import subprocess
    import sys

    from conftest import ROOT

    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "table1.py")], capture_output=True, text=True, check=True
    )
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("(")]
    assert [ln.split()[0] for ln in lines] == ["(a)", "(b)", "(c)", "(d)"]
    # row (c): 10x6 6 10x14 10 4 4 0 yes yes yes
    assert lines[2].split()[1:11] == ["10x6", "6", "10x14", "10", "4", "4", "0", "yes", "yes", "yes"]
    assert lines[3].split()[8:11] == ["yes", "no", "-"]
