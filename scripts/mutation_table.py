#!/usr/bin/env python
"""The validation's mutation check: break the implementation on purpose and
see which of the fast validation rows fail
(`rolldrake.simulation.validation.mutations`: a Fig. 6 point-contact run of
0.3 s, Fig. 3(a) commanded down at 0.3 g and 1 g and its threshold bisected,
about 10 s of runs).

    python scripts/mutation_table.py       # writes docs/data/mutations.json

scripts/gen_docs.py renders the JSON as docs/generated/mutations.md;
tests/test_validation_mutations.py recomputes the table and compares.
"""

from __future__ import annotations

import json
from pathlib import Path

from rolldrake.simulation.validation.mutations import fast_runs, mutation_table

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "mutations.json"


def main() -> int:
    table = mutation_table(fast_runs())
    OUT.write_text(json.dumps(table, indent=2) + "\n")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
