"""Current loop of sec. 6.2 (Swarm.set_drive(..., current_loop=True), engine Drive.raw = 2)."""
import numpy as np
import pytest

import fwmav_swarm as fs

DT = fs.DEFAULT_DT


def test_current_loop_tracks_ohms_law_set_point():
    s = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=1, mode="bench")
    s.set_drive(vpp=1.0, vb=2.5, freq=23.0, current_loop=True)
    s.step(2000)
    err, ref = [], []
    for _ in range(217):
        s.step(1)
        err.append(s.cl_i_ref[0] - s.cl_i_meas[0])
        ref.append(s.cl_i_ref[0])
    err, ref = np.array(err), np.array(ref)
    # the set point is the commanded driver output over the nominal resistance
    vcmd = np.clip(0.5 * 1.0 * np.sin(s._e.drive_phase[0]) / 2.5, -1, 1) * s.params(0).V_supply
    assert abs(s.cl_i_ref[0, 0] - vcmd[0] / s.params(0).R0) < 0.02  # one substep of phase apart
    assert np.sqrt(np.mean(err ** 2)) < 0.1 * np.sqrt(np.mean(ref ** 2))
    assert np.all(np.abs(s.cl_voltage) <= s.params(0).V_supply + 1e-12)
    assert np.allclose(s.voltage, s.cl_voltage)


def test_set_drive_keeps_and_switches_the_current_loop():
    s = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=3, mode="bench")
    s.set_drive(vpp=1.0, current_loop=[True, False, True])
    s.set_drive(vpp=1.1)  # keeps the choice
    assert list(s.current_loop) == [True, False, True]
    s.step(50)
    assert np.all(s.cl_integral[1] == 0) and np.any(s.cl_integral[0] != 0)
    s.set_voltage(np.zeros((3, 2)))
    s.step(5)
    with pytest.raises(ValueError):
        s.set_drive(current_loop=np.ones((2, 2)))


def test_hot_windings_lose_lift_open_loop_but_not_in_the_current_loop():
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=4, mode="bench")
    for i in (1, 3):  # windings at 85 degC: R up by 20 %
        p = s.params(i)
        p.T_amb = 85.0
        s.set_params(i, p)
    s.reset()
    s.set_drive(vpp=np.array([[1.39], [1.39], [0.93], [0.93]]), vb=2.5, freq=23.0,
                current_loop=[False, False, True, True])
    s.step(2500)
    s.reset_accumulators()
    s.step(int(round(10 / 23 / DT)))
    fz = s.means()["lc_force"][:, 2]
    assert fz[1] < 0.92 * fz[0]
    assert abs(fz[3] / fz[2] - 1) < 0.02


def test_40s_hover_power_bench_run():
    """Issue 3: over 40 s at hover power, open-loop voltage drive loses lift as the motor heats,
    while the current loop holds mean lift within 2 %."""
    s = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=2, mode="bench")
    s.set_drive(vpp=np.array([[1.39], [0.93]]), vb=2.5, freq=23.0, current_loop=[False, True])
    s.step(int(round(0.5 / DT)))  # start-up transient
    n_win = int(round(23 / 23 / DT))  # 23 strokes = 1 s windows
    lifts = []
    while s.time[0] < 40.0:
        s.reset_accumulators()
        s.step(n_win)
        lifts.append(s.means()["lc_force"][:, 2].copy())
    lifts = np.array(lifts)
    first, last = lifts[:3].mean(0), lifts[-3:].mean(0)
    assert s.T_winding[0].min() > 55.0  # the motors did heat
    assert last[0] < 0.93 * first[0]  # open loop: lift lost (about 11 %)
    assert np.max(np.abs(lifts[:, 1] / first[1] - 1)) < 0.02  # current loop: held within 2 %
