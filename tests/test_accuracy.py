"""The accuracy test of issue 14 at the default substep (fwmav_swarm.checks.accuracy; the table of
candidates is benchmarks/bench_accuracy.py's, in docs/performance.md): the engine at DEFAULT_DT
against itself at DEFAULT_DT / 4. The position figure is flown under the closed-loop hover (the
uncontrolled vehicle amplifies any error ~1000 times over 2 s: docs/performance.md)."""
from __future__ import annotations

import numpy as np
import pytest

import fwmav_swarm as fs
from fwmav_swarm.checks.accuracy import BOUNDS, compare, figures


@pytest.fixture(scope="module")
def result():
    return compare(fs.DEFAULT_DT)


@pytest.mark.parametrize("figure", ["lift_rel", "amplitude_rel", "case_temp_K", "position_m"])
def test_default_substep_within_bound(result, figure):
    assert result["errors"][figure] <= BOUNDS[figure], result["errors"]


def test_the_hover_holds_its_set_point(result):
    # the position figure is that of a vehicle in flight near (0, 0, 1 m), not of one on the ground
    assert result["hover_offset_m"] < 0.1, result


def test_position_error_converges_at_a_high_order():
    """The stoppers' contact switches are located (engine.cpp): the hover's position error falls at
    least 8-fold per halving of dt (RK4: 16) between 0.4 and 0.2 ms; before, the damper's jump at
    each touch-down made it first order."""
    a = figures(4.0e-4, thermal_s=0.0)
    b = figures(2.0e-4, coarse_dt=4.0e-4, thermal_s=0.0)  # the same control instants
    c = figures(1.0e-4, coarse_dt=4.0e-4, thermal_s=0.0)
    e1 = np.max(np.linalg.norm(a.position - c.position, axis=1))
    e2 = np.max(np.linalg.norm(b.position - c.position, axis=1))
    assert e1 / e2 > 8.0, (e1, e2)


def test_lanes_do_not_change_the_figures():
    a = compare(4.0e-4, lanes=1, thermal_s=1.0)
    b = compare(4.0e-4, lanes=fs.Swarm.MAX_LANES, thermal_s=1.0)
    assert a["errors"] == b["errors"]
