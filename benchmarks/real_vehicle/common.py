"""Shared bench measurements for the real-vehicle evidence scripts (docs/real-vehicle-evidence.md).

Everything goes through the public API (fwmav_swarm.Swarm, Vehicle). The bench mode clamps the
whole vehicle to the virtual load cell with both wings driven alike (as validation.py's pitch
check does), so lc_force[:, 2] is the lift of both wings and the hover drive is where it equals
the vehicle's weight."""
from __future__ import annotations

import math

import numpy as np

import fwmav_swarm as fs

FREQ = 23.0          # [Hz] Table 6.1
DT = 2.0e-4          # [s] default engine substep
SETTLE = 0.6         # [s] wing start-up before averaging (as validation.check_pitch_oscillation)
BEATS = 10           # averaged wing beats


def bench(vehicles: list, vpp, freq: float = FREQ, settle: float = SETTLE, beats: int = BEATS,
          current_loop: bool = True) -> dict:
    """Run every vehicle i at driver amplitude vpp[i] (V pk-pk, vb = 2.5 V) on the bench, cold start,
    with the current loop of sec. 6.2 on (as in flight and in the calibration) unless current_loop=False.
    Returns per vehicle: lift [N] (both wings), current [A RMS, left motor], rpm (mean |theta_dot| x
    30/pi, left), stroke [deg pk-pk, left, over the last 2 beats], p_elec [W, both motors]."""
    vpp = np.asarray(vpp, float)
    s = fs.Swarm(list(vehicles), mode="bench", dt=DT)
    s.set_drive(vpp=vpp[:, None], vb=2.5, freq=freq, phase=0.0, current_loop=current_loop)
    n_beat = int(round(1.0 / (freq * DT)))
    s.step(int(round(settle / DT)))
    s.reset_accumulators()
    s.step((beats - 2) * n_beat)
    th = np.empty((2 * n_beat, len(vpp)))
    for j in range(2 * n_beat):
        s.step(1)
        th[j] = s.theta[:, 0]
    m = s.means()
    return {
        "lift": m["lc_force"][:, 2].copy(),
        "current": m["current_rms"][:, 0].copy(),
        "rpm": m["mean_abs_theta_dot"][:, 0] * 30.0 / math.pi,
        "stroke": np.degrees(th.max(0) - th.min(0)),
        "p_elec": m["p_elec"].sum(1).copy(),
    }


def hover_points(vehicles: list, weights, lo: float = 0.4, hi: float = 3.6, n: int = 9,
                 current_loop: bool = True) -> dict:
    """Hover drive of each vehicle (lift = weights[i]) on the bench, by a coarse batched sweep of the
    driver amplitude followed by one batched refinement (3 amplitudes within +-3 % of the first
    estimate, linear interpolation). Returns the drive and the bench quantities interpolated there."""
    k = len(vehicles)
    weights = np.asarray(weights, float)
    grid = np.linspace(lo, hi, n)
    r = bench([v for v in vehicles for _ in grid], np.tile(grid, k), current_loop=current_loop)
    lift = r["lift"].reshape(k, n)
    est = np.array([np.interp(weights[i], lift[i], grid) for i in range(k)])
    if np.any(lift.max(1) < weights) or np.any(lift.min(1) > weights):
        raise RuntimeError(f"hover outside the sweep [{lo}, {hi}] V: lift range {lift.min(1)}..{lift.max(1)} N")
    fine = est[:, None] * np.array([0.97, 1.0, 1.03])[None, :]
    r2 = bench([v for v in vehicles for _ in range(3)], fine.ravel(), current_loop=current_loop)
    out = {"vpp": np.empty(k)}
    keys = ("lift", "current", "rpm", "stroke", "p_elec")
    for key in keys:
        out[key] = np.empty(k)
    for i in range(k):
        L = r2["lift"].reshape(k, 3)[i]
        order = np.argsort(L)
        vh = float(np.interp(weights[i], L[order], fine[i][order]))
        out["vpp"][i] = vh
        for key in keys:
            y = r2[key].reshape(k, 3)[i]
            out[key][i] = float(np.interp(vh, fine[i], y))
    return out
