"""The accuracy test of issue 14 at the default substep (fwmav_swarm.checks.accuracy; the table of
candidates is benchmarks/bench_accuracy.py's, in docs/performance.md): the engine at DEFAULT_DT
against itself at DEFAULT_DT / 4."""
from __future__ import annotations

import pytest

import fwmav_swarm as fs
from fwmav_swarm.checks.accuracy import BOUNDS, compare


@pytest.fixture(scope="module")
def result():
    return compare(fs.DEFAULT_DT)


@pytest.mark.parametrize("figure", ["lift_rel", "amplitude_rel", "case_temp_K"])
def test_default_substep_within_bound(result, figure):
    assert result["errors"][figure] <= BOUNDS[figure], result["errors"]


@pytest.mark.xfail(strict=True, reason="body position after 2 s of uncontrolled free flight: ~0.1 m error at "
                                       "0.2 ms, converging slowly (docs/performance.md, accuracy)")
def test_default_substep_position_within_1_mm(result):
    assert result["errors"]["position_m"] <= BOUNDS["position_m"], result["errors"]


def test_lanes_do_not_change_the_figures():
    a = compare(4.0e-4, n=fs.Swarm.MAX_LANES, lanes=1, thermal_s=1.0)
    b = compare(4.0e-4, n=fs.Swarm.MAX_LANES, thermal_s=1.0)
    assert a["errors"] == b["errors"]
