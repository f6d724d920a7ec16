"""The default substep: >= 100 per wing beat, and halving it changes mean lift and amplitude < 1 %."""
import numpy as np

import fwmav_swarm as fs


def bench_means(dt, vpp=2.2, freq=23.0):
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=1, mode="bench", dt=dt)
    s.set_drive(vpp=vpp, vb=2.5, freq=freq)
    s.step(int(round(0.8 / dt)))
    # 10 wing beats, flap angle sampled every substep; mean lift from the RK4-weighted integral
    s.reset_accumulators()
    th = []
    for _ in range(int(round(10 / freq / dt))):
        s.step(1)
        th.append(s.theta[0, 0])
    return s.means()["lc_force"][0, 2], np.ptp(th)


def test_default_dt_has_100_substeps_per_beat():
    assert 1.0 / (23.0 * fs.DEFAULT_DT) >= 100


def test_halving_dt_changes_lift_and_amplitude_below_1_percent():
    l1, a1 = bench_means(fs.DEFAULT_DT)
    l2, a2 = bench_means(fs.DEFAULT_DT / 2)
    assert l1 > 0.02  # a real lift, not a near-zero number
    assert abs(l1 - l2) / abs(l2) < 0.01, (l1, l2)
    assert abs(a1 - a2) / abs(a2) < 0.01, (a1, a2)
