"""What the per-call benchmarks share: the median of warm calls and the
grasps of growing m and n they time (bench/track.py, bench/squeeze_qp.py)."""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from conftest import chain_grasp_dict  # noqa: E402

from rolldrake.simulation.plant.generated_hand import GeneratedHand  # noqa: E402
from rolldrake.simulation.scenario import Move, Scenario, load_scenario  # noqa: E402


def median_us(fn, n: int, warm: int = 50) -> float:
    """Median cost [us] of n calls of fn after `warm` untimed ones."""
    for _ in range(warm):
        fn()
    t = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(t)


def per_call_cases() -> dict:
    """name -> Scenario: the Fig. 6 grasp with its SDF hand, one disc held by
    three fingers, Fig. 3(c) with three-joint fingers, chains of 2 to 6 discs."""
    tmp = Path(tempfile.mkdtemp())
    cases = {
        "Fig. 6 (SDF hand)": load_scenario(),
        "disc3 (3 fingers)": Scenario(grasp=str(ROOT / "models/grasps/disc3.yaml")),
        "Fig. 3(c), 3 joints": Scenario(
            grasp=str(ROOT / "models/grasps/fig3c.yaml"), generated_hand=GeneratedHand(joints=3)
        ),
    }
    for m in (2, 3, 4, 6):
        p = tmp / f"chain{m}.yaml"
        p.write_text(yaml.safe_dump(chain_grasp_dict(m)))
        cases[f"chain of {m}"] = Scenario(grasp=str(p), moves=[Move("d0.y", 0.0)])
    return cases
