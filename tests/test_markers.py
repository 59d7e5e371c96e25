"""The `slow` marks (tests/conftest.py SLOW) name tests that exist: a renamed test would silently lose its mark."""

from __future__ import annotations

import re
from pathlib import Path

from conftest import SLOW

TESTS = Path(__file__).resolve().parent


def test_every_slow_entry_names_a_test_function():
    missing = []
    for entry in SLOW:
        file, name = entry.split("::")
        path = TESTS / file
        if not path.exists() or not re.search(rf"^def {re.escape(name)}\(", path.read_text(), re.M):
            missing.append(entry)
    assert not missing, missing
    assert len(SLOW) == len(set(SLOW))
