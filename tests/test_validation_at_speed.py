"""The at-speed rows of the condition_3 topic: the spinning pair in Drake
(rolldrake.simulation.validation.at_speed)."""

import numpy as np

from rolldrake.simulation.validation import at_speed


def test_pair_holds_below_and_leaves_above_the_critical_speed():
    rows, curves = at_speed.at_speed_rows(duration=0.1)
    assert [r.kind for r in rows] == ["verdict"] * 3
    assert all(r.passed for r in rows), [(r.name, r.predicted, r.measured, r.note) for r in rows]
    slow, force, fast = rows
    # the rest prediction is "holds" at both speeds; at speed it is "holds" at 0.8, "leaves" at 1.25 Omega*
    assert (slow.predicted, fast.predicted) == (0.0, 1.0)  # exact: outcomes are 0 or 1
    assert abs(force.predicted - 0.36) < 1e-3  # F - m R Omega^2 = 1 - 0.64 N, on the run's logged states
    slow_c, fast_c = curves["0.8 Omega*"], curves["1.25 Omega*"]
    assert np.max(slow_c["gap"]) < 0.0  # pressed in all along (7 um at the start, drifting out)
    assert np.max(fast_c["gap"]) > 5 * at_speed.GAP_LEFT  # well apart (5.4 mm), not at the threshold
