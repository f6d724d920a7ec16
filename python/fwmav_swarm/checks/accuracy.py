"""Numerical accuracy of the engine at a substep dt, against the same engine at dt / 4 (issue 14).

The start state is bench_engine.py's: the default vehicle in free flight, at rest 1 m above the
ground, drive V_pp = 2.0 V, V_b = 2.5 V, f = 23 Hz, here with each vehicle's motor friction and speed
sampled from the spreads of sec. 3.2.1 (variation_seed), so that the vehicles differ. Four figures,
each compared per vehicle and the worst vehicle reported:

- mean lift over 10 wing beats: the vertical aerodynamic force of both wings (body frame, the
  RK4-weighted integral acc_wing_force over the 10 beats, divided by their duration); bound 0.5 %;
- flap amplitude: half the peak-to-peak flap angle over the 10th beat, sampled at the coarse step's
  substeps (the fine run at the same instants); bound 0.5 %;
- case temperature after 10 s (the hotter motor); bound 0.05 K. Over 10 s an uncontrolled vehicle
  climbs, tumbles and lands; the figure is taken in bench mode (body clamped, same drive), where the
  motors work the same way for the whole 10 s;
- body position after 2 s of free flight; bound 1 mm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..swarm import Swarm
from ..vehicle import Vehicle

VPP, VB, FREQ = 2.0, 2.5, 23.0
BEATS = 10
LIFT_REL, AMP_REL, TCASE_K, POS_M = 5e-3, 5e-3, 0.05, 1e-3
BOUNDS = {"lift_rel": LIFT_REL, "amplitude_rel": AMP_REL, "case_temp_K": TCASE_K, "position_m": POS_M}


@dataclass
class Figures:
    lift: np.ndarray        # mean lift over 10 beats per vehicle [N]
    amplitude: np.ndarray   # flap amplitude over the 10th beat per vehicle and wing [rad]
    case_temp: np.ndarray   # hotter case after 10 s per vehicle [degC]
    position: np.ndarray    # body position after 2 s per vehicle [m]


def _swarm(n: int, mode: str, dt: float, seed: int, lanes: int | None) -> Swarm:
    s = Swarm(Vehicle.load(), n=n, mode=mode, dt=dt, variation_seed=seed, lanes=lanes, threads=0)
    p = np.zeros((n, 3))
    p[:, 2] = 1.0
    s.reset(positions=p)
    s.set_drive(vpp=VPP, vb=VB, freq=FREQ)
    return s


def _steps(t: float, dt: float) -> int:
    return int(round(t / dt))


def figures(dt: float, n: int = 8, seed: int = 1, lanes: int | None = None, coarse_dt: float | None = None,
            thermal_s: float = 10.0) -> Figures:
    """The four figures at substep dt; coarse_dt: the sampling grid of the flap amplitude (dt itself
    for the coarse run, the coarse run's dt for the fine one)."""
    coarse_dt = dt if coarse_dt is None else coarse_dt
    beat = 1.0 / FREQ
    s = _swarm(n, "free", dt, seed, lanes)
    s.reset_accumulators()
    k10 = _steps(BEATS * beat, dt)
    s.step(k10)
    m = s.means()
    lift = m["wing_force"][:, :, 2].sum(axis=1)
    # flap amplitude over the 10th beat, sampled on the coarse grid
    s2 = _swarm(n, "free", dt, seed, lanes)
    r = int(round(coarse_dt / dt))
    k9 = _steps((BEATS - 1) * beat, coarse_dt) * r
    s2.step(k9)
    kb = _steps(beat, coarse_dt)
    snaps = s2.step_sampled(kb * r, [r * (j + 1) for j in range(kb)])
    th = np.asarray(snaps.theta)  # (kb, n, 2)
    amp = 0.5 * (th.max(axis=0) - th.min(axis=0))
    # position after 2 s of free flight
    s3 = _swarm(n, "free", dt, seed, lanes)
    s3.step(_steps(2.0, dt))
    pos = np.array(s3.pos, copy=True)
    # case temperature after 10 s (bench mode)
    s4 = _swarm(n, "bench", dt, seed, lanes)
    s4.step(_steps(thermal_s, dt))
    tc = np.array(s4.T_case, copy=True).max(axis=1)
    return Figures(lift, amp, tc, pos)


def compare(dt: float, n: int = 8, seed: int = 1, lanes: int | None = None, thermal_s: float = 10.0) -> dict:
    """Errors of the run at dt against dt / 4, worst vehicle, and whether each is within its bound."""
    a = figures(dt, n, seed, lanes, thermal_s=thermal_s)
    b = figures(dt / 4.0, n, seed, lanes, coarse_dt=dt, thermal_s=thermal_s)
    err = {
        "lift_rel": float(np.max(np.abs(a.lift - b.lift) / np.abs(b.lift))),
        "amplitude_rel": float(np.max(np.abs(a.amplitude - b.amplitude) / np.abs(b.amplitude))),
        "case_temp_K": float(np.max(np.abs(a.case_temp - b.case_temp))),
        "position_m": float(np.max(np.linalg.norm(a.position - b.position, axis=1))),
    }
    ok = {k: err[k] <= BOUNDS[k] for k in err}
    return {"dt": dt, "n": n, "errors": err, "bounds": dict(BOUNDS), "within": ok, "passes": all(ok.values()),
            "lift_N": float(np.mean(b.lift)), "amplitude_rad": float(np.mean(b.amplitude)),
            "case_temp_C": float(np.mean(b.case_temp)), "rise_2s_m": float(np.mean(b.position[:, 2] - 1.0))}
