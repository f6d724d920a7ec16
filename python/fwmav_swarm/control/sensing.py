"""Sensing as on the testbed (sec. 6.3): motion capture at 120 Hz with latency and noise, an optional
IMU, and the motor electronics (case temperature and current). Controllers see only these.

All arrays are over agents (first axis N); nothing loops over agents.

    sens = Sensors(n, MocapConfig(latency=0.01), seed=1)
    sens.sample(swarm)            # the runner calls this at every mocap frame (120 Hz)
    m = sens.read(t)              # what the controller knows at time t: a Measurement
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .. import _engine
from ..swarm import euler_zyx


@dataclass
class MocapConfig:
    """Motion capture (Vicon Bonita, 6 cameras, sec. 6.3). Noise and latency are estimates: the thesis
    gives only the rate."""
    rate: float = 120.0          # [Hz] frame rate (sec. 6.3)
    latency: float = 0.010       # [s] frame time to delivery (estimate: camera exposure, processing, Ethernet)
    pos_noise: float = 0.2e-3    # [m] 1-sigma per axis, white (estimate for 6.5 mm markers)
    att_noise: float = 0.2 * np.pi / 180  # [rad] 1-sigma per axis, small rotation noise (estimate)
    fit_window: float = 0.045    # [s] the estimator fits position and velocity over this many seconds of frames


@dataclass
class ImuConfig:
    """Optional body-rate gyro (the thesis vehicle has none; for experiments)."""
    enabled: bool = False
    gyro_noise: float = 0.02     # [rad/s] 1-sigma white noise per sample
    gyro_bias: float = 0.005     # [rad/s] 1-sigma constant bias per agent and axis


@dataclass
class Measurement:
    """What a controller knows at time t (all (N, ...) arrays, world frame unless noted)."""
    t: float
    frame_time: float            # [s] time of the newest delivered mocap frame
    pos: np.ndarray              # (N, 3) [m] position (fitted over the window, at frame_time)
    vel: np.ndarray              # (N, 3) [m/s] velocity (slope of the fit)
    euler: np.ndarray            # (N, 3) [rad] roll, pitch, yaw (Z-Y-X, eq. 6.4), fitted
    euler_rate: np.ndarray       # (N, 3) [rad/s] their rates (or body rates from the IMU if enabled)
    T_case: np.ndarray           # (N, 2) [°C] motor case temperature (thermistor on the electronics)
    current: np.ndarray          # (N, 2) [A] motor current (current sensor, ACS714)
    valid: bool = True           # False until enough frames have arrived


def _small_rotation_quat(rv: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors -> (N, 4) quaternions."""
    ang = np.linalg.norm(rv, axis=1)
    half = 0.5 * ang
    s = np.where(ang > 1e-12, np.sin(half) / np.maximum(ang, 1e-12), 0.5)
    return np.concatenate([np.cos(half)[:, None], rv * s[:, None]], 1)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], -1)


def _noisy_euler_numpy(quat: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The NumPy twin of _engine.noisy_euler (cpp/include/fwmav/mocap.hpp): Z-Y-X Euler angles (N, 3)
    of the attitudes quat (N, 4) rotated by the body-frame rotation vectors rot (N, 3) [rad]."""
    return euler_zyx(_qmul(quat, _small_rotation_quat(rot)))


class Sensors:
    """Motion capture frames with latency and noise, an estimator over the delivered frames, an optional
    IMU, and the motor electronics."""

    def __init__(self, n: int, mocap: MocapConfig | None = None, imu: ImuConfig | None = None,
                 seed: int | None = None):
        self.n = int(n)
        self.mocap = mocap or MocapConfig()
        self.imu = imu or ImuConfig()
        self.rng = np.random.default_rng(seed)
        self.frames: deque = deque()   # (t, pos (N,3), euler (N,3)), oldest first
        self._bias = self.rng.normal(0.0, self.imu.gyro_bias, (self.n, 3))
        self._yaw_offset = np.zeros(self.n)  # unwrapping of yaw across frames
        self._last_yaw = None
        self._gyro = np.zeros((self.n, 3))
        self._T_case = np.zeros((self.n, 2))
        self._current = np.zeros((self.n, 2))

    @property
    def period(self) -> float:
        return 1.0 / self.mocap.rate

    def sample(self, swarm) -> None:
        """Takes one mocap frame of the true state now (and the electronics' readings)."""
        self.sample_state(float(swarm.time.max()), swarm.pos, swarm.quat, swarm.omega, swarm.T_case, swarm.current)

    def sample_snapshot(self, snaps, j: int) -> None:
        """Takes the mocap frame from snapshot j of a Swarm.step_sampled call (same as sample() would
        have taken at that substep)."""
        self.sample_state(float(snaps.time[j].max()), snaps.pos[j], snaps.quat[j], snaps.omega[j], snaps.T_case[j],
                          snaps.current[j])

    def sample_state(self, t: float, pos, quat, omega, T_case, current) -> None:
        """One mocap frame at time t [s] from true (N, ...) arrays: pos [m], quat (w, x, y, z), omega
        [rad/s, body], T_case [°C], current [A]."""
        self.sample_frames([t], *(np.asarray(x)[None] for x in (pos, quat, omega, T_case, current)))

    NOISE_BLOCK_FRAMES = 32   # frames of standard normal draws fetched from the generator at once

    def _unit_draws(self, J: int) -> np.ndarray:
        """The next J frames' standard normal draws, (J, channels, n, 3): position, attitude (and
        gyro if the IMU is on), in the order `rng.normal` would have drawn them one frame at a time.

        They come from blocks of NOISE_BLOCK_FRAMES frames drawn in one call (a generator fills an
        array with the same numbers as consecutive calls would give, so the noise is the same to the
        last bit; per-frame calls cost more than the rest of a frame at a vectorised env's sizes):
        a view into the block when it holds all J. The block is part of the object, so a pickled
        (checkpointed) Sensors continues the same sequence. The channel count is fixed per block:
        switching the IMU on or off mid-run takes effect from the next block."""
        ch = 3 if self.imu.enabled else 2
        parts = []
        while J:
            blk = getattr(self, "_noise", None)
            if blk is None or self._noise_k >= len(blk) or blk.shape[1] != ch:
                blk = self._noise = self.rng.standard_normal((self.NOISE_BLOCK_FRAMES, ch, self.n, 3))
                self._noise_k = 0
            take = min(J, len(blk) - self._noise_k)
            parts.append(blk[self._noise_k:self._noise_k + take])
            self._noise_k += take
            J -= take
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def sample_frames(self, times, pos, quat, omega, T_case, current) -> None:
        """J consecutive mocap frames: times (J,) [s], the true arrays (J, N, ...) (snapshots of one
        engine call). The same as J calls of `sample_state` in time order, with the noise and attitude
        arithmetic done once for all J frames (element by element, so the numbers are the same); the
        yaw unwrapping and the storing go frame by frame, and the electronics and the gyro are read
        at the last frame."""
        times = np.asarray(times, float)
        J, n, c = len(times), self.n, self.mocap
        if not J:
            return
        z = self._unit_draws(J)                                                       # (J, ch, n, 3)
        P = pos + c.pos_noise * z[:, 0]
        Eul = _engine.noisy_euler(np.asarray(quat).reshape(J * n, 4),
                                  (c.att_noise * z[:, 1]).reshape(J * n, 3)).reshape(J, n, 3)
        # unwrap yaw so that fits and differences are continuous (the first frame as is)
        off, last = self._yaw_offset, self._last_yaw
        for j in range(J):
            e = Eul[j]
            if last is not None:
                off = off - 2 * np.pi * np.round((e[:, 2] + off - last) / (2 * np.pi))
            e[:, 2] += off
            last = e[:, 2].copy()
            self._store(float(times[j]), P[j], e)
        self._yaw_offset, self._last_yaw = off, last
        self._T_case, self._current = np.array(T_case[J - 1], float), np.array(current[J - 1], float)
        if self.imu.enabled:
            self._gyro = omega[J - 1] + self._bias + self.imu.gyro_noise * z[J - 1, 2]

    def _store(self, t: float, pos, e) -> None:
        """Keeps a frame (t, pos, euler), dropping those too old for any later fit."""
        c = self.mocap
        self.frames.append((t, pos, e))
        keep = c.latency + c.fit_window + 2.0 / c.rate
        while self.frames and self.frames[0][0] < t - keep:
            self.frames.popleft()

    def read(self, t: float) -> Measurement:
        """Delivered frames (taken at least `latency` before t), fitted over `fit_window`: a straight
        line per coordinate by least squares, evaluated at the newest frame. (control.sensor_bank's
        SensorBank is the same over many copies, bit for bit.)"""
        fit, fr = self._fit_frames(t)
        if fit is None:
            z = np.zeros((self.n, 3))
            last = fr[-1] if fr else None
            return Measurement(t, last[0] if last else -np.inf, last[1] if last else z, z,
                               last[2] if last else z, z, self._T_case, self._current, valid=False)
        t_new = fit[-1][0]
        ts = np.array([f[0] for f in fit]) - t_new
        P = np.stack([f[1] for f in fit])  # (K, N, 3)
        E = np.stack([f[2] for f in fit])
        tm = ts.mean()
        w = (ts - tm) / np.sum((ts - tm) ** 2)
        vp = np.einsum("k,knj->nj", w, P)
        ve = np.einsum("k,knj->nj", w, E)
        p0 = P.mean(0) - vp * tm
        e0 = E.mean(0) - ve * tm
        rate = self._gyro.copy() if self.imu.enabled else ve
        return Measurement(t, t_new, p0, vp, e0, rate, self._T_case, self._current, valid=True)

    def _fit_frames(self, t: float):
        """The frames `read(t)` fits, or None with the delivered ones if fewer than two are delivered."""
        c = self.mocap
        fr = [f for f in self.frames if f[0] <= t - c.latency + 1e-9]
        if len(fr) < 2:
            return None, fr
        t_new = fr[-1][0]
        fit = [f for f in fr if f[0] >= t_new - c.fit_window - 1e-9]
        if len(fit) < 2:
            fit = [f for f in self.frames if f[0] <= t_new][-2:]
        return fit, fr
