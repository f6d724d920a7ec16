"""Wind over the field: steady + discrete 1-cosine gusts + random-Fourier-mode turbulence.

    w = WindField(scn.world.wind, seed=scn.simulation.seed, duration_s=scn.simulation.duration_s)
    swarm.set_wind(w.at(swarm.pos, t))          # (N, 3) [m/s], one uniform wind per vehicle

The model (docs/scenarios.md, "Wind model"):

- steady: the constant vector `steady_mps`.
- gusts: Poisson arrivals at `rate_hz`. Each gust has a peak `A ~ U[0.5, 1] speed_mps`, a heading
  `mean +- U(direction_spread_deg)` (mean: `direction_deg`, or the steady wind's heading), a vertical
  component `+-vertical_fraction A`, and the 1-cosine shape of the aviation discrete gust,
  `g(tau) = A/2 (1 - cos(2 pi tau / duration_s))` for `0 <= tau <= duration_s`. The gust front is
  carried downwind with the steady horizontal wind (frozen flow): a vehicle at distance `s` downwind
  of the field centre sees it `s / |U|` later (no delay when |U| < 0.05 m/s).
- turbulence: `n_modes` Fourier modes, `u(p, t) = sigma sqrt(6/M) sum_m a_m cos(k_m (p - U t) + w_m t + phi_m)`,
  wave vectors with uniform random direction and magnitude `exp(N(0, 0.5)) / length_scale_m`,
  amplitude directions `a_m` unit and perpendicular to `k_m` (divergence-free), angular frequencies
  `w_m ~ N(0, 1/time_scale_s)`, phases uniform. Each component then has RMS `intensity_mps`; the
  field is correlated over ~length_scale_m in space and ~time_scale_s in time and advected by U.

All draws come from `numpy.random.default_rng(seed)`; the same seed gives the same wind.
"""
from __future__ import annotations

import math

import numpy as np

from .scenario import Wind


class WindField:
    def __init__(self, cfg: Wind, seed: int = 0, duration_s: float = 600.0, field_size_m=(20.0, 20.0)):
        self.cfg = cfg
        rng = np.random.default_rng([int(seed), 0x57494E44])  # "WIND": independent of the other streams
        self.steady = np.asarray(cfg.steady_mps, float)
        U = self.steady[:2]
        self.U_h = float(np.hypot(*U))
        self.adv_dir = U / self.U_h if self.U_h >= 0.05 else np.zeros(2)
        self.center = 0.5 * np.asarray(field_size_m, float)
        g = cfg.gusts
        # gusts
        self.g_t0 = np.zeros(0)
        if g.enabled and g.rate_hz > 0 and g.speed_mps > 0:
            half_cross = 0.5 * float(np.hypot(*field_size_m)) / self.U_h if self.U_h >= 0.05 else 0.0
            t_lo, t_hi = -half_cross - g.duration_s, duration_s + half_cross
            n = rng.poisson(g.rate_hz * (t_hi - t_lo))
            self.g_t0 = np.sort(rng.uniform(t_lo, t_hi, n))
            amp = rng.uniform(0.5, 1.0, n) * g.speed_mps
            if g.direction_deg is not None:
                mean = math.radians(g.direction_deg)
            else:
                mean = math.atan2(U[1], U[0]) if self.U_h > 1e-9 else 0.0
            head = mean + np.radians(rng.uniform(-g.direction_spread_deg, g.direction_spread_deg, n))
            vz = g.vertical_fraction * amp * rng.choice([-1.0, 1.0], n)
            self.g_vec = np.stack([amp * np.cos(head), amp * np.sin(head), vz], 1)  # peak vectors (n, 3)
            self.g_T = float(g.duration_s)
            self.g_half_cross = half_cross
        # turbulence
        tb = cfg.turbulence
        self.t_on = bool(tb.enabled and tb.intensity_mps > 0)
        if self.t_on:
            M = int(tb.n_modes)
            d = rng.normal(size=(M, 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            kmag = np.exp(rng.normal(0.0, 0.5, M)) / tb.length_scale_m
            self.k = d * kmag[:, None]
            r = rng.normal(size=(M, 3))
            a = np.cross(d, r)
            self.a = a / np.linalg.norm(a, axis=1, keepdims=True)
            self.w = rng.normal(0.0, 1.0 / tb.time_scale_s, M)
            self.phase = rng.uniform(0, 2 * np.pi, M)
            self.t_scale = tb.intensity_mps * math.sqrt(6.0 / M)

    def gust(self, pos: np.ndarray, t: float) -> np.ndarray:
        pos = np.asarray(pos, float).reshape(-1, 3)
        out = np.zeros((len(pos), 3))
        if self.g_t0.size == 0:
            return out
        s = (pos[:, :2] - self.center) @ self.adv_dir  # distance downwind of the centre [m]
        delay = s / self.U_h if self.U_h >= 0.05 else np.zeros(len(pos))
        # gusts that can be active anywhere in the field now
        lo = np.searchsorted(self.g_t0, t - self.g_T - self.g_half_cross - 1e-9)
        hi = np.searchsorted(self.g_t0, t + self.g_half_cross + 1e-9, side="right")
        if hi <= lo:
            return out
        tau = (t - delay)[:, None] - self.g_t0[None, lo:hi]
        shape = np.where((tau >= 0) & (tau <= self.g_T), 0.5 * (1 - np.cos(2 * np.pi * tau / self.g_T)), 0.0)
        return shape @ self.g_vec[lo:hi]

    def turbulence(self, pos: np.ndarray, t: float) -> np.ndarray:
        pos = np.asarray(pos, float).reshape(-1, 3)
        return _turbulence_many([self], [pos], [t])

    def at(self, pos: np.ndarray, t: float) -> np.ndarray:
        """Wind [m/s] at positions (N, 3) [m] and time t [s], (N, 3)."""
        return WindField.at_many([self], [pos], [t])

    @staticmethod
    def at_many(fields: list, positions: list, times) -> np.ndarray:
        """`at` of each field of `fields` at its own positions (n_i, 3) [m] and time [s], the rows
        one after another, (sum n_i, 3): the vectorised env's copies in one call. The turbulence of
        all fields is computed at once, element by element, so each field's rows are exactly what
        `at` gives for that field alone."""
        pos = [np.asarray(p, float).reshape(-1, 3) for p in positions]
        out = np.repeat(_stacked(fields)["steady"][:, 0], [len(p) for p in pos], axis=0)
        if any(f.g_t0.size for f in fields):
            out = out + np.concatenate([f.gust(p, t) for f, p, t in zip(fields, pos, times)])
        return out + _turbulence_many(fields, pos, times)


def _turbulence_many(fields: list, pos: list, times) -> np.ndarray:
    """The turbulence of each field at its positions and time, rows one after another (R, 3) [m/s]:
    u = t_scale sum_m a_m cos(k_m (p - U t) + w_m t + phi_m), in C++ (cpp/include/fwmav/turbulence.hpp:
    each row summed over its modes in a fixed order, so that a field's rows do not depend on the
    other fields in the call). Fields with the same mode count and the same number of rows (the
    vectorised env's copies) are computed in one call, others one by one."""
    counts = [len(p) for p in pos]
    out = np.zeros((sum(counts), 3))
    on = [f.t_on for f in fields]
    if not out.size or not any(on):
        return out
    if len(fields) > 1 and (not all(on) or len({len(f.w) for f in fields}) > 1 or len(set(counts)) > 1):
        r = 0
        for f, p, t, n in zip(fields, pos, times, counts):
            if f.t_on:
                out[r:r + n] = _turbulence_many([f], [p], [t])
            r += n
        return out
    st = _stacked(fields)
    from .. import _engine
    return _engine.turbulence(np.asarray(counts, np.int64), np.concatenate(pos) if len(pos) > 1 else pos[0],
                              np.asarray(times, float), st["steady"], st["k"], st["a"], st["w"], st["phase"],
                              st["t_scale"])


def _turbulence_numpy(fields: list, pos: list, times) -> np.ndarray:
    """The NumPy twin of the C++ turbulence (_turbulence_many's batched case: fields with the same
    mode count and number of rows)."""
    st = _stacked(fields)
    P = np.stack(pos)                                                     # (E, n, 3)
    t = np.asarray(times, float)[:, None, None]                           # (E, 1, 1)
    U, k, w, ph, a, scale = (st[nm] for nm in ("steady", "k", "w", "phase", "a", "t_scale"))
    q = P - U * t
    arg = q[..., 0:1] * k[..., 0] + q[..., 1:2] * k[..., 1] + q[..., 2:3] * k[..., 2] + w * t + ph
    c = np.cos(arg)                                                       # (E, n, M)
    u = np.stack([np.sum(c * a[..., j], axis=-1) for j in range(3)], -1)
    return (u * scale).reshape(-1, 3)


_STACK: dict = {}   # the last fields' parameters, stacked (the vectorised env calls with the same fields every step)


def _stacked(fields: list) -> dict:
    """Per-field parameters stacked over `fields` with a row axis of 1: steady (E, 1, 3), k, a
    (E, 1, M, 3), w, phase (E, 1, M), t_scale (E, 1, 1); computed once for the same fields in a row."""
    key = tuple(map(id, fields))
    hit = _STACK.get("key")
    if hit is not None and hit == key and all(x is y for x, y in zip(_STACK["fields"], fields)):
        return _STACK["arrays"]
    arr = {"steady": np.stack([f.steady for f in fields])[:, None]}
    if all(f.t_on for f in fields) and len({len(f.w) for f in fields}) == 1:
        arr.update({nm: np.stack([getattr(f, nm) for f in fields])[:, None] for nm in ("k", "a", "w", "phase")})
        arr["t_scale"] = np.array([f.t_scale for f in fields])[:, None, None]
    _STACK.clear()
    _STACK.update(key=key, fields=tuple(fields), arrays=arr)
    return arr
