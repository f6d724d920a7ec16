"""SensorBank (the vectorised env's motion capture over copies, control.sensor_bank) against its
sequential twin, one `Sensors` per copy (control.sensing): frame after frame, with copies in and out
of step, every measurement bitwise equal, in the configurations whose code paths differ (the IMU on,
a fit window of 8 or more frames where numpy sums pairwise, a ring that has to grow, no latency)."""
import numpy as np
import pytest

from fwmav_swarm.control.sensing import ImuConfig, MocapConfig, Sensors
from fwmav_swarm.control.sensor_bank import SensorBank

FIELDS = ("pos", "vel", "euler", "euler_rate", "T_case", "current")


def _truth(rng, R):
    q = rng.normal(size=(R, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return (rng.normal(size=(R, 3)), q, rng.normal(size=(R, 3)), 25 + 30 * rng.random((R, 2)),
            0.3 * rng.random((R, 2)))


CONFIGS = {
    "default": (MocapConfig(), ImuConfig()),
    "imu": (MocapConfig(latency=0.004), ImuConfig(enabled=True, gyro_noise=0.03, gyro_bias=0.01)),
    "long_window": (MocapConfig(fit_window=0.11, pos_noise=1e-3), ImuConfig()),   # 13 fit frames: pairwise sums
    # frames 3x closer than the rate (the ring, sized for the rate, must grow) and no latency
    "crowded_no_latency": (MocapConfig(rate=400.0, latency=0.0, fit_window=0.02), ImuConfig()),
}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_bank_equals_a_sensors_per_copy(name):
    mocap, imu = CONFIGS[name]
    E, N, steps = 5, 3, 70
    rng = np.random.default_rng(7)
    ref = [Sensors(N, mocap, imu, seed=[11, e]) for e in range(E)]
    bank = SensorBank(E, N, mocap, imu)
    # copy 1 has taken frames before it joins (as a copy reset mid-run does); the others start empty
    for k in range(3):
        x = _truth(rng, N)
        ref[1].sample_state(k / mocap.rate, *x)
    for e in range(E):
        bank.load_copy(e, ref[e])
    # the copies' clocks differ (copies out of step); each frame is taken by a random subset of copies
    t = np.array([3 / mocap.rate if e == 1 else 0.0 for e in range(E)]) + rng.random(E) * 0.003
    K0 = bank.K
    gap = (0.3 if name == "crowded_no_latency" else 1.0) / mocap.rate      # [s] between a copy's frames
    for step in range(steps):
        J = int(rng.integers(0, 6))
        take = rng.random((J, E)) < 0.8
        times = t[None] + (np.arange(J)[:, None] + 1) * gap
        truth = [_truth(rng, E * N) for _ in range(J)]
        stacked = [np.stack([x[i] for x in truth]) if J else np.zeros((0, E * N, 4 if i == 1 else 3)) for i in range(5)]
        bank.sample_frames(times, take, *stacked)
        for j in range(J):
            for e in np.flatnonzero(take[j]):
                rows = slice(e * N, (e + 1) * N)
                ref[e].sample_state(float(times[j, e]), *(x[rows] for x in truth[j]))
        t = t + (J + rng.random(E)) * gap
        m, per = bank.read(t)
        for e in range(E):
            want = ref[e].read(float(t[e]))
            got = per[e]
            assert got.valid == want.valid and got.t == want.t and got.frame_time == want.frame_time, (step, e)
            for f in FIELDS:
                assert np.array_equal(getattr(got, f), getattr(want, f)), (name, step, e, f)
                assert np.array_equal(getattr(m, f)[e * N:(e + 1) * N], getattr(want, f)), (name, step, e, f)
            assert np.all(m.valid[e * N:(e + 1) * N] == want.valid)
    if name == "crowded_no_latency":
        assert bank.K > K0            # frames closer than the ring assumed: it grew, and stayed equal


def test_bank_takes_more_frames_in_one_call_than_a_noise_block_holds():
    """A call of 2.5 noise blocks of frames (a long period at a high frame rate) draws the blocks one
    after another, as the copy's Sensors does."""
    mocap = MocapConfig(rate=1000.0, latency=0.0)
    E, N, J = 2, 3, int(2.5 * Sensors.NOISE_BLOCK_FRAMES)
    rng = np.random.default_rng(5)
    ref = [Sensors(N, mocap, seed=e) for e in range(E)]
    bank = SensorBank(E, N, mocap)
    for e in range(E):
        bank.load_copy(e, ref[e])
    times = np.repeat((np.arange(J) / mocap.rate)[:, None], E, 1)
    truth = [_truth(rng, E * N) for _ in range(J)]
    bank.sample_frames(times, np.ones((J, E), bool), *(np.stack([x[i] for x in truth]) for i in range(5)))
    for e in range(E):
        rows = slice(e * N, (e + 1) * N)
        ref[e].sample_frames(times[:, e], *(np.stack([x[i][rows] for x in truth]) for i in range(5)))
    m, per = bank.read(np.full(E, times[-1, 0]))
    for e in range(E):
        want = ref[e].read(float(times[-1, 0]))
        for f in FIELDS:
            assert np.array_equal(getattr(per[e], f), getattr(want, f)), (e, f)


def test_bank_reads_invalid_until_two_frames_are_delivered():
    """Before two frames have been delivered a copy's measurement is invalid, holding its newest
    delivered frame (zeros before any), as Sensors.read."""
    mocap = MocapConfig(latency=0.01)
    E, N = 2, 4
    rng = np.random.default_rng(3)
    ref = [Sensors(N, mocap, seed=e) for e in range(E)]
    bank = SensorBank(E, N, mocap)
    for e in range(E):
        bank.load_copy(e, ref[e])
    m, per = bank.read(np.zeros(E))
    assert not m.valid.any() and np.all(m.pos == 0) and np.all(np.isneginf(m.frame_time))
    x = _truth(rng, E * N)
    bank.sample_frames(np.zeros((1, E)), np.array([[True, False]]), *(a[None] for a in x))
    ref[0].sample_state(0.0, *(a[:N] for a in x))
    for t in (0.005, 0.011):
        m, per = bank.read(np.full(E, t))
        for e in range(E):
            want = ref[e].read(t)
            assert per[e].valid is False and want.valid is False and per[e].frame_time == want.frame_time
            assert np.array_equal(per[e].pos, want.pos) and np.array_equal(per[e].euler, want.euler)


def test_load_copy_refuses_other_settings():
    bank = SensorBank(2, 3, MocapConfig())
    with pytest.raises(ValueError, match="copy 1 needs a Sensors of 3 agents"):
        bank.load_copy(1, Sensors(4))
    with pytest.raises(ValueError, match="mocap and IMU settings"):
        bank.load_copy(0, Sensors(3, MocapConfig(latency=0.02)))
