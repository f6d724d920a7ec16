"""The motion capture of many scenario copies at once: `SensorBank` (the vectorised env's sensing,
envs.vector).

E copies' `Sensors` (control.sensing: mocap frames with latency and noise, the estimator's fit over
the delivered frames, the optional IMU, the electronics) with their state held as arrays over copies:
each copy's frames in a ring of K slots, (E, K) frame times, (K, E N, 3) noisy positions and
unwrapped attitudes. A period's frames and the next measurement then cost a fixed number of numpy
calls however many copies there are, and copies out of step (reset at different steps, so taking
their frames at different substeps) need no grouping.

Each copy computes what its own `Sensors` computes, with the same operations on the same numbers in
the same order (bit for bit): its noise comes from its own generator in the same blocks, its yaw is
unwrapped over its own frames, and its fit (C++, _engine.mocap_fit) sums its own frames in time
order with NumPy's roundings. `Sensors` is the sequential twin: tests/test_vector_env.py
runs copies here against separate PettingZoo envs (which use `Sensors`) through whole episodes and
asserts equal observations.

    bank = SensorBank(E, N, mocap, imu)
    bank.load_copy(e, sensors)                 # copy e takes over a Sensors' state (at its reset)
    bank.sample_frames(times, take, pos, quat, omega, T_case, current)   # J frames, (J, E) mask
    m, per_copy = bank.read(t)                 # stacked Measurement over E N rows, and one per copy
"""
from __future__ import annotations

import copy

import numpy as np

from .. import _engine
from .sensing import ImuConfig, Measurement, MocapConfig, Sensors


class SensorBank:
    """E copies of `Sensors` over N agents each, as arrays over copies (module docstring). Rows are
    copy-major (copy e owns rows e N .. e N + N - 1)."""

    def __init__(self, copies: int, n: int, mocap: MocapConfig | None = None, imu: ImuConfig | None = None):
        self.E, self.N = int(copies), int(n)
        if self.E < 1 or self.N < 1:
            raise ValueError(f"SensorBank: expected at least one copy of at least one agent, got {copies} x {n}")
        self.R = R = self.E * self.N
        self.mocap = mocap or MocapConfig()
        self.imu = imu or ImuConfig()
        c = self.mocap
        self.keep = c.latency + c.fit_window + 2.0 / c.rate     # as Sensors._store: frames older than this go
        # ring slots: every kept frame and the newest, with room for frames closer than one period
        # apart (frame times fall on substeps); _grow doubles it if a kept frame would be overwritten
        self.K = int(np.ceil(self.keep * c.rate * 1.25)) + 4
        self.times = np.full((self.E, self.K), -np.inf)          # [s] each copy's frame times by slot
        self.count = np.zeros(self.E, np.int64)                  # frames each copy has stored ever
        # by slot and copy (a copy's N rows of one slot contiguous: stores and gathers move whole blocks)
        self.pos = np.zeros((self.K, self.E, self.N, 3))         # [m] noisy positions
        self.eul = np.zeros((self.K, self.E, self.N, 3))         # [rad] noisy, yaw-unwrapped attitudes
        self.yaw_offset = np.zeros(R)                            # [rad] unwrapping of yaw across frames
        self.last_yaw = np.zeros(R)                              # [rad] the last frame's unwrapped yaw
        self.started = np.zeros(self.E, bool)                    # the copy has a last yaw
        self.T_case = np.zeros((R, 2))                           # [°C] the electronics at the last frame
        self.current = np.zeros((R, 2))                          # [A]
        self.gyro = np.zeros((R, 3))                             # [rad/s] the IMU at the last frame
        self.bias = np.zeros((R, 3))                             # [rad/s] each agent's gyro bias
        self.rngs: list = [None] * self.E                        # each copy's own generator
        self.ch = 3 if self.imu.enabled else 2
        # each copy's unit normal draws: the rest of its current block of NOISE_BLOCK_FRAMES frames, then
        # (drawn when a call needs frames beyond it) the next block, as Sensors._unit_draws draws them
        B = Sensors.NOISE_BLOCK_FRAMES
        self.noise = np.zeros((self.E, 2 * B, self.ch, self.N, 3))
        self.noise_k = np.zeros(self.E, np.int64)                # next frame in `noise`
        self.noise_n = np.zeros(self.E, np.int64)                # frames in `noise`
        self._copies = np.arange(self.E)

    # ------------------------------------------------------------------ copies
    def _rows(self, es: np.ndarray):
        """The rows of copies es (ascending): a slice when es is every copy."""
        if len(es) == self.E:
            return slice(None)
        return (es[:, None] * self.N + np.arange(self.N)).ravel()

    def load_copy(self, e: int, s: Sensors) -> None:
        """Copy e continues from the state of `s` (a Sensors of N agents with this bank's settings):
        its frames, yaw unwrapping, electronics, gyro, generator and noise block."""
        if s.n != self.N or s.mocap != self.mocap or s.imu != self.imu:
            raise ValueError(f"SensorBank.load_copy: copy {e} needs a Sensors of {self.N} agents with the bank's "
                             f"mocap and IMU settings, got {s.n} agents, {s.mocap}, {s.imu}")
        rows = slice(e * self.N, (e + 1) * self.N)
        frames = list(s.frames)
        while len(frames) > self.K:
            self._grow()
        self.times[e] = -np.inf
        for j, f in enumerate(frames):
            self.times[e, j] = f[0]
            self.pos[j, e] = f[1]
            self.eul[j, e] = f[2]
        self.count[e] = len(frames)
        self.started[e] = s._last_yaw is not None
        self.yaw_offset[rows] = s._yaw_offset
        self.last_yaw[rows] = s._last_yaw if s._last_yaw is not None else 0.0
        self.T_case[rows], self.current[rows], self.gyro[rows], self.bias[rows] = s._T_case, s._current, s._gyro, s._bias
        self.rngs[e] = copy.deepcopy(s.rng)     # its own from here on (s may go on drawing from s.rng)
        blk = getattr(s, "_noise", None)
        self.noise_k[e] = 0
        if blk is not None and blk.shape[1] == self.ch and s._noise_k < len(blk):
            self.noise_n[e] = len(blk) - s._noise_k
            self.noise[e, :self.noise_n[e]] = blk[s._noise_k:]
        else:   # Sensors would draw a new block at its next frame
            self.noise_n[e] = 0

    def _chronological(self, serial: np.ndarray, slot: np.ndarray):
        """Each copy's frames oldest first: (E, K) times (-inf where none) and (K, E, N, 3) positions and
        attitudes, for (E, K) frame serials and their slots."""
        K, E, N = self.K, self.E, self.N
        S = np.where(serial >= 0, np.take_along_axis(self.times, slot, 1), -np.inf)
        idx = (slot.T * E + self._copies).ravel()
        P = np.take(self.pos.reshape(K * E, N * 3), idx, axis=0).reshape(K, E, N, 3)
        A = np.take(self.eul.reshape(K * E, N * 3), idx, axis=0).reshape(K, E, N, 3)
        return S, P, A

    def _ring(self):
        serial = self.count[:, None] - self.K + np.arange(self.K)   # (E, K) frame serials, oldest first
        return serial, serial % self.K

    def _grow(self) -> None:
        """Doubles the ring (each copy's frames kept in time order from slot 0)."""
        K = self.K
        S, P, A = self._chronological(*self._ring())
        self.times = np.full((self.E, 2 * K), -np.inf)
        self.times[:, :K] = S
        self.pos, self.eul = np.zeros((2 * K,) + P.shape[1:]), np.zeros((2 * K,) + A.shape[1:])
        self.pos[:K], self.eul[:K] = P, A
        self.K = 2 * K
        self.count[:] = K       # slots 0..K-1 hold the old ring oldest first (-inf times: no frame)

    # ------------------------------------------------------------------ frames
    def _draws(self, n: np.ndarray) -> None:
        """Makes the next n[e] frames of draws of every copy available in `noise` from noise_k on."""
        B = Sensors.NOISE_BLOCK_FRAMES
        for e in np.flatnonzero(self.noise_k + n > self.noise_n):
            k, m = int(self.noise_k[e]), int(self.noise_n[e])
            blocks = -(-(int(n[e]) - (m - k)) // B)          # new blocks needed (more than one: J > B frames)
            total = m - k + blocks * B
            if total > self.noise.shape[1]:
                grown = np.zeros((self.E, total) + self.noise.shape[2:])
                grown[:, :self.noise.shape[1]] = self.noise
                self.noise = grown
            self.noise[e, :m - k] = self.noise[e, k:m]
            for b in range(blocks):   # straight into the bank: the same numbers as new arrays
                self.rngs[e].standard_normal(out=self.noise[e, m - k + b * B:m - k + (b + 1) * B])
            self.noise_k[e], self.noise_n[e] = 0, total

    def sample_frames(self, times, take, pos, quat, omega, T_case, current) -> None:
        """J mocap frames: times (J, E) [s] (each copy's frame time), take (J, E) bool (the copies that
        take frame j), and the true state of every row at each frame, (J, R, ...): pos [m], quat
        (w, x, y, z), omega [rad/s, body], T_case [°C], current [A] (a step_sampled call's snapshots).
        Copies in step (every copy takes every frame): the noise, the attitudes and the storing once
        for all J frames; only the yaw unwrapping goes frame by frame."""
        times, take = np.asarray(times, float), np.asarray(take, bool)
        J = len(times)
        if not J:
            return
        c, E, N, R = self.mocap, self.E, self.N, self.R
        n = take.sum(0)
        self._draws(n)
        if take.all():
            z = self.noise[self._copies[None], self.noise_k[None] + np.arange(J)[:, None]]   # (J, E, ch, N, 3)
            P = pos + c.pos_noise * z[:, :, 0].reshape(J, R, 3)
            Eul = _engine.noisy_euler(np.ascontiguousarray(quat).reshape(J * R, 4),
                                      (c.att_noise * z[:, :, 1]).reshape(J * R, 3)).reshape(J, R, 3)
            for j in range(J):
                self._unwrap(Eul[j, :, 2], slice(None), self._copies)
            self._store(self._copies, times, P, Eul)
            self._electronics(slice(None), T_case[J - 1], current[J - 1], omega[J - 1], z[J - 1, :, 2:])
        else:
            last_j = np.where(n > 0, J - 1 - np.argmax(take[::-1], axis=0), -1)
            seen = np.zeros(E, np.int64)
            for j in range(J):
                es = np.flatnonzero(take[j])
                if not len(es):
                    continue
                rows = self._rows(es)
                zj = self.noise[es, self.noise_k[es] + seen[es]]                                # (len(es), ch, N, 3)
                seen[es] += 1
                P = pos[j][rows] + c.pos_noise * zj[:, 0].reshape(-1, 3)
                e = _engine.noisy_euler(np.ascontiguousarray(quat[j][rows]), c.att_noise * zj[:, 1].reshape(-1, 3))
                self._unwrap(e[:, 2], rows, es)
                self._store(es, times[j:j + 1, es], P[None], e[None])
                done = last_j[es] == j       # the copies' last frame of the call: their electronics and gyro
                if done.any():
                    drows = self._rows(es[done])
                    self._electronics(drows, T_case[j][drows], current[j][drows], omega[j][drows], zj[done, 2:])
        self.noise_k += n

    def _unwrap(self, yaw: np.ndarray, rows, es: np.ndarray) -> None:
        """Unwraps one frame's yaw (rows of copies es) in place, as Sensors.sample_frames: a copy's
        first frame as is, then the whole turns that keep it continuous with the last frame."""
        off = self.yaw_offset[rows]
        turns = 2 * np.pi * np.round((yaw + off - self.last_yaw[rows]) / (2 * np.pi))
        first = ~self.started[es]
        if first.any():
            turns[np.repeat(first, self.N)] = 0.0
        off = off - turns
        yaw += off
        self.yaw_offset[rows] = off
        self.last_yaw[rows] = yaw
        self.started[es] = True

    def _store(self, es: np.ndarray, t: np.ndarray, P: np.ndarray, Eul: np.ndarray) -> None:
        """Stores F frames of copies es: t (F, len(es)) [s], P and Eul (F, len(es) N, 3), dropping what
        Sensors._store drops (a slot is overwritten only when its frame is out of the newest frame's
        kept window; else the ring grows)."""
        E, N, F = self.E, self.N, len(t)
        slots = (self.count[es, None] + np.arange(F)) % self.K                          # (len(es), F)
        while F > self.K or np.any(self.times[es[:, None], slots] >= (t[-1] - self.keep)[:, None]):
            self._grow()
            slots = (self.count[es, None] + np.arange(F)) % self.K
        self.times[es[:, None], slots] = t.T
        kr = (slots.T * E + es).ravel()
        self.pos.reshape(self.K * E, N * 3)[kr] = P.reshape(F * len(es), N * 3)
        self.eul.reshape(self.K * E, N * 3)[kr] = Eul.reshape(F * len(es), N * 3)
        self.count[es] += F

    def _electronics(self, rows, T_case, current, omega, z_gyro) -> None:
        """The electronics' and the gyro's readings at a copy's last frame (z_gyro: that frame's gyro
        draws, (copies, 1, N, 3); unused without the IMU)."""
        self.T_case[rows] = T_case
        self.current[rows] = current
        if self.imu.enabled:
            self.gyro[rows] = omega + self.bias[rows] + self.imu.gyro_noise * z_gyro.reshape(-1, 3)

    # ------------------------------------------------------------------ the estimator
    def read(self, t) -> tuple[Measurement, list]:
        """What every copy's controller knows at its time t (E,) [s]: as `Sensors.read` of each copy
        (the fit in C++, _engine.mocap_fit, with NumPy's order of operations). Returns the
        measurements stacked over all R rows (t, frame_time and valid per row) and one Measurement per
        copy (views of the stacked rows)."""
        c, E, N = self.mocap, self.E, self.N
        t = np.asarray(t, float).reshape(E)
        p0, vp, e0, ve, t_new, valid = _engine.mocap_fit(self.times, self.count, self.pos, self.eul, t, c.latency,
                                                         c.fit_window, self.keep)
        vr = np.repeat(valid, N)
        rate = ve
        if self.imu.enabled:
            rate = np.where(vr[:, None], self.gyro, 0.0)
        Tc, cur = self.T_case.copy(), self.current.copy()
        m = Measurement(t=np.repeat(t, N), frame_time=np.repeat(t_new, N), pos=p0, vel=vp, euler=e0,
                        euler_rate=rate, T_case=Tc, current=cur, valid=vr)
        per = []
        for e, (te, tn, ok) in enumerate(zip(t.tolist(), t_new.tolist(), valid.tolist())):
            sl = slice(e * N, (e + 1) * N)
            per.append(Measurement(te, tn, p0[sl], vp[sl], e0[sl], rate[sl], Tc[sl], cur[sl], valid=ok))
        return m, per
