"""twist_lift_factor acts as the thesis's L_correct / D_correct (Table 4.6, issue 13): the lift factor
scales the translational force perpendicular to the strip's air-relative velocity, the drag factor the
part along it. At fixed prescribed kinematics a drag factor therefore leaves the mean lift unchanged
and raises the aerodynamic power; a lift factor scales the lift about in proportion."""
import math

import numpy as np

import fwmav_swarm as fs


def _prescribed(cases, f=21.0, pp=132.0):
    """Mean lift per wing [N] and aerodynamic power per wing [W] at Table 4.6's kinematics
    (21 Hz, 132 deg pk-pk flap, 45 deg pitch), one Swarm for all cases."""
    vs = []
    for c in cases:
        v = fs.Vehicle.load("thesis_3g2")
        if c is not None:
            v.effects["twist_lift_factor"] = {"on": True, "params": [float(c[0]), float(c[1])]}
        vs.append(v)
    spb = 240
    s = fs.Swarm(vs, mode="prescribed", dt=1.0 / (f * spb))
    s.set_prescribed(f, math.radians(pp / 2), math.radians(45.0), 2.0)
    s.reset()
    s.step(spb)
    s.reset_accumulators()
    s.step(3 * spb)
    m = s.means()
    return m["wing_force"][:, :, 2].mean(1), m["p_aero"] / 2.0


def test_drag_factor_keeps_lift_and_raises_power_lift_factor_scales_lift():
    L, P = _prescribed([None, (1.0, 1.0), (1.0, 2.0), (1.0, 2.6192), (0.5, 1.0), (0.9074, 1.0)])
    # on with (1, 1) is the model itself (only rounding of the split differs)
    assert abs(L[1] / L[0] - 1) < 1e-9 and abs(P[1] / P[0] - 1) < 1e-9
    # drag factor > 1: lift unchanged within 1 %, aerodynamic power up (drag does the work)
    for k in (2, 3):
        assert abs(L[k] / L[0] - 1) < 0.01, (L[k], L[0])
        assert P[k] > 1.3 * P[0], (P[k], P[0])
    assert P[3] > P[2]
    # lift factor < 1: lift down about in proportion (the rotational force, eq. 2.10, is not scaled)
    assert 0.40 < L[4] / L[0] < 0.60, L[4] / L[0]
    assert 0.88 < L[5] / L[0] < 0.93, L[5] / L[0]
    # lift is perpendicular to the air velocity: it does (almost) no work
    assert abs(P[4] / P[0] - 1) < 0.05


def test_effect_off_is_bit_identical_to_the_model_without_the_effect_entry():
    """The effect switched off with factors set gives exactly the result of the plain vehicle."""
    v0 = fs.Vehicle.load("thesis_3g2")
    v1 = fs.Vehicle.load("thesis_3g2")
    v1.effects["twist_lift_factor"] = {"on": False, "params": [0.6, 1.9]}
    s = fs.Swarm([v0, v1], mode="bench")
    s.set_drive(vpp=1.2, vb=2.5, freq=23.0)
    s.step(600)
    assert np.array_equal(s.theta[0], s.theta[1]) and np.array_equal(s.means()["lc_force"][0], s.means()["lc_force"][1])
