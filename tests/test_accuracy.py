"""The accuracy test of issue 14 at the default substep (fwmav_swarm.checks.accuracy; the table of
candidates is benchmarks/bench_accuracy.py's, in docs/performance.md): the engine at DEFAULT_DT
against itself at DEFAULT_DT / 4. The position figure is flown under the closed-loop hover (the
uncontrolled vehicle amplifies any error ~1000 times over 2 s: docs/performance.md)."""
from __future__ import annotations

import numpy as np
import pytest

import fwmav_swarm as fs
from fwmav_swarm.checks.accuracy import BOUNDS, _swarm, compare


@pytest.fixture(scope="module")
def result():
    return compare(fs.DEFAULT_DT)


@pytest.mark.parametrize("figure", ["lift_rel", "amplitude_rel", "case_temp_K", "position_m"])
def test_default_substep_within_bound(result, figure):
    assert result["errors"][figure] <= BOUNDS[figure], result["errors"]


def test_the_hover_holds_its_set_point(result):
    # the position figure is that of a vehicle in flight near (0, 0, 1 m), not of one on the ground
    assert result["hover_offset_m"] < 0.1, result


def test_stopper_switches_keep_rk4_high_order():
    """The stoppers' contact switches are located (engine.cpp, step_group): over the first 0.1 s of
    uncontrolled flight (every wing hits its stoppers twice per beat; no ground contact) the
    position error against 0.05 ms falls at least 6-fold when dt halves from 0.4 to 0.2 ms
    (measured 12.5, order 3.7); it was 1.9 on main (b6bf52b) while the damper's jump at each touch-down
    was integrated across."""
    def pos(dt):
        s = _swarm(8, "free", dt, 1, None)
        s.step(int(round(0.1 / dt)))
        return np.array(s.pos, copy=True)
    ref = pos(5.0e-5)
    e1 = np.max(np.linalg.norm(pos(4.0e-4) - ref, axis=1))
    e2 = np.max(np.linalg.norm(pos(2.0e-4) - ref, axis=1))
    assert e1 / e2 > 6.0, (e1, e2)


def test_lanes_do_not_change_the_figures():
    a = compare(4.0e-4, lanes=1, thermal_s=1.0)
    b = compare(4.0e-4, lanes=fs.Swarm.MAX_LANES, thermal_s=1.0)
    assert a["errors"] == b["errors"]
