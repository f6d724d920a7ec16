"""twist_lift_factor acts on lift and drag as the thesis's L_correct and D_correct do (sec. 4.7.1,
Table 4.6): at fixed prescribed kinematics a drag factor > 1 leaves the lift as it is and costs
aerodynamic power; a lift factor scales the lift about in proportion and leaves the drag's power."""
from __future__ import annotations

import math

import numpy as np
import pytest

import fwmav_swarm as fs

F, SPB = 21.0, 240   # Table 4.6's rigid-wing kinematics: 21 Hz, 132 deg pk-pk, +-45 deg pitch


def _prescribed(factors):
    vs = []
    for f in factors:
        v = fs.Vehicle.load()
        if f is not None:   # written directly: Table 4.6's D_correct (2.62) is outside the typical range
            v.effects["twist_lift_factor"] = {"on": True, "params": [float(f[0]), float(f[1])]}
        vs.append(v)
    s = fs.Swarm(vs, mode="prescribed", dt=1.0 / (F * SPB))
    for i in range(len(vs)):
        p = s.params(i)
        p.pk_freq, p.pk_theta_amp, p.pk_theta_mean = F, math.radians(66.0), 0.0
        p.pk_phi_amp, p.pk_phi_sharpness = math.radians(45.0), 2.0
        s.set_params(i, p)
    s.reset()
    s.step(SPB)
    s.reset_accumulators()
    s.step(4 * SPB)
    m = s.means()
    return m["wing_force"][:, :, 2].mean(1), m["p_aero"]


def test_drag_factor_keeps_lift_and_costs_power_lift_factor_scales_lift():
    lift, power = _prescribed([None, (1.0, 1.0), (1.0, 2.6192), (0.6133, 1.0)])
    assert lift[1] == pytest.approx(lift[0], rel=1e-9) and power[1] == pytest.approx(power[0], rel=1e-9)
    assert lift[2] == pytest.approx(lift[0], rel=0.01)        # drag factor: lift unchanged within 1 %
    assert power[2] > 1.5 * power[0]                          # ... and the power rises
    assert lift[3] / lift[0] == pytest.approx(0.6133, abs=0.05)   # lift factor: lift about in proportion
    assert power[3] < power[0]


def test_effect_off_is_the_baseline_bit_for_bit():
    lift, power = _prescribed([None, None])
    assert np.array_equal(lift[0], lift[1]) and np.array_equal(power[0], power[1])
