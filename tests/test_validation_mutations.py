"""Mutation test of the validation: each deliberate break of the
implementation (rolldrake.simulation.validation.mutations) makes some of the
fast rows fail, unless it is listed below as not caught with its reason; the
committed table docs/data/mutations.json is what the code gives now."""

import json
from pathlib import Path

import pytest

from rolldrake.simulation.validation import mutations as M

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "mutations.json"

#: mutations the fast rows do not catch, and why (docs/decisions/validation-tolerances.md, "Mutations")
NOT_CAUGHT = {
    # equivalent, for any grasp of discs under uniform gravity: M_B^-1 h_B is the same translation g of every
    # object, which moves no contact point relative to another, so D_O M_B^-1 h_B = 0 and no row can see it
    "eq11_no_gravity",
}


@pytest.fixture(scope="module")
def table():
    return M.mutation_table(M.fast_runs())


def test_unmutated_fast_rows_pass(table):
    assert table["baseline_failed"] == [] and table["rows"] == 11


@pytest.mark.parametrize("name", sorted(set(M.mutations({}).keys())))
def test_each_mutation_is_caught_or_known(table, name):
    m = table["mutations"][name]
    if name in NOT_CAUGHT:
        assert m["caught_by"] == [] and m["largest_rise_of_error_over_tolerance"] < 1.0
    else:
        assert m["caught_by"], f"{name} ({m['what']}) passes every fast row"


def test_the_rows_that_catch_them(table):
    """Which rows catch what (a sign of eq. 6 by eq. 6's rows, eq. 11's terms by eq. 11's, a radius 10 % off by
    eq. 6's right.phi-dot, each cone edge by the threshold of the move it binds in)."""
    caught = {k: m["caught_by"] for k, m in table["mutations"].items()}
    assert all(r.startswith("eq. 6") for r in caught["eq6_sign"] + caught["B_transposed"])
    for radius in ("D_O_radius_i", "D_O_radius_l", "D_O_radius_l_50"):
        assert "eq. 6 p_B-dot = B zeta-dot: right.phi-dot (not in zeta)" in caught[radius]
    for term in ("eq11_no_fingers", "eq11_no_DOdot"):
        assert caught[term] and all(r.startswith("eq. 11") for r in caught[term])
    assert caught["cone_edge_1"] == ["fig3a: threshold peak of the downward move"]
    assert caught["cone_edge_0"] == ["fig3a: threshold peak of the downward move of right.y"]
    # the equivalent mutant changes nothing at all (exact: the term is zero, up to rounding of a zero sum)
    assert table["mutations"]["eq11_no_gravity"]["largest_rise_of_error_over_tolerance"] < 1e-3


def test_committed_table_is_up_to_date(table):
    committed = json.loads(DATA.read_text())
    assert committed == json.loads(json.dumps(table)), "run scripts/mutation_table.py and scripts/gen_docs.py"
