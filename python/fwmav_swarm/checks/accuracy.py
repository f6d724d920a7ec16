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
- body position after 2 s of free flight under the closed-loop hover of chapter 6; bound 1 mm.
  From the same start state, every vehicle flies the PID hover at (0, 0, 1 m) (control.pid,
  default gains) through its own calibration, updated once per wing beat at the same instants in
  both runs (every round(1 / (f dt)) coarse substeps), from its true state (no sensor noise or
  latency: the figure measures the engine's numerics, not the sensors), on voltage drive (the
  engine's digital current loop runs once per substep, so at dt / 4 it would be another,
  faster controller, not the same one integrated more finely). The calibration is an input of the
  controller, measured once (CALIBRATION_DT) and the same in both runs.

Why not the uncontrolled vehicle (docs/performance.md, "Accuracy of the substep"): it is unstable.
A change of 1e-6 rad/s in its initial body rate moves its position after 2 s by 1.2e-5 m, growing
about like t^3 as its attitude error grows (and three of the eight hit the ground near 1.7 s),
so the error of any step at 0.1 s is amplified ~1000 times by 2 s: the open-loop figure measures
the vehicle's instability rather than the integrator. It is still reported (open_loop_position_m,
no bound).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..swarm import Swarm, euler_zyx
from ..vehicle import Vehicle

VPP, VB, FREQ = 2.0, 2.5, 23.0
BEATS = 10
LIFT_REL, AMP_REL, TCASE_K, POS_M = 5e-3, 5e-3, 0.05, 1e-3
BOUNDS = {"lift_rel": LIFT_REL, "amplitude_rel": AMP_REL, "case_temp_K": TCASE_K, "position_m": POS_M}
HOVER_S = 2.0            # [s] closed-loop flight before the position is compared
CALIBRATION_DT = 2.0e-4  # [s] substep of the calibration the controller flies by (fixed: an input)
_CALIBRATIONS: dict = {}


@dataclass
class Figures:
    lift: np.ndarray        # mean lift over 10 beats per vehicle [N]
    amplitude: np.ndarray   # flap amplitude over the 10th beat per vehicle and wing [rad]
    case_temp: np.ndarray   # hotter case after 10 s per vehicle [degC]
    position: np.ndarray    # body position after 2 s of closed-loop hover per vehicle [m]
    open_loop: np.ndarray   # body position after 2 s of uncontrolled flight per vehicle [m]


def _swarm(n: int, mode: str, dt: float, seed: int, lanes: int | None) -> Swarm:
    s = Swarm(Vehicle.load(), n=n, mode=mode, dt=dt, variation_seed=seed, lanes=lanes, threads=0)
    p = np.zeros((n, 3))
    p[:, 2] = 1.0
    s.reset(positions=p)
    s.set_drive(vpp=VPP, vb=VB, freq=FREQ)
    return s


def _steps(t: float, dt: float) -> int:
    return int(round(t / dt))


def calibration(n: int, seed: int):
    """The hover's calibration of the n vehicles (voltage drive), measured once per process."""
    from ..control.calibration import Procedure, run_calibration
    key = (n, seed)
    if key not in _CALIBRATIONS:
        proc = Procedure(average_strokes=19, current_loop=False, dt=CALIBRATION_DT)
        _CALIBRATIONS[key] = run_calibration(Vehicle.load(), n_vehicles=n, variation_seed=seed, procedure=proc)
    return _CALIBRATIONS[key]


def true_measurement(s: Swarm, t: float):
    """What the controller would know with perfect sensing: the state itself (world frame; Z-Y-X
    Euler angles and their rates from the body rates)."""
    from ..control.sensing import Measurement
    e = euler_zyx(s.quat)
    r, p = e[:, 0], e[:, 1]
    P, Q, R = np.asarray(s.omega).T
    sq = Q * np.sin(r) + R * np.cos(r)
    rates = np.stack([P + sq * np.tan(p), Q * np.cos(r) - R * np.sin(r), sq / np.cos(p)], -1)
    return Measurement(t, t, np.array(s.pos), s.vel_world, e, rates, np.array(s.T_case), np.array(s.current))


def hover_position(dt: float, coarse_dt: float, n: int, seed: int, lanes: int | None) -> np.ndarray:
    """Position after HOVER_S of the closed-loop hover from the start state (module docstring)."""
    from ..control.pid import Controller
    calib = calibration(n, seed)
    s = _swarm(n, "free", dt, seed, lanes)
    ctl = Controller(calib, setpoint=[0.0, 0.0, 1.0])
    r = int(round(coarse_dt / dt))
    per = int(round(1.0 / (FREQ * coarse_dt))) * r  # substeps per control update, the same instants at dt and dt / 4
    total = _steps(HOVER_S, coarse_dt) * r
    k = 0
    while k < total:
        vpp, vb = ctl.update(true_measurement(s, k * dt))
        s.set_drive(vpp=vpp, vb=vb, freq=FREQ)
        m = min(per, total - k)
        s.step(m)
        k += m
    return np.array(s.pos, copy=True)


def figures(dt: float, n: int = 8, seed: int = 1, lanes: int | None = None, coarse_dt: float | None = None,
            thermal_s: float = 10.0) -> Figures:
    """The four figures (and the open-loop position) at substep dt; coarse_dt: the grid of the flap
    amplitude's samples and of the hover's control updates (dt itself for the coarse run, the coarse
    run's dt for the fine one)."""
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
    # position after 2 s of free flight: closed-loop hover, and uncontrolled (reported only)
    pos = hover_position(dt, coarse_dt, n, seed, lanes)
    s3 = _swarm(n, "free", dt, seed, lanes)
    s3.step(_steps(HOVER_S, dt))
    open_loop = np.array(s3.pos, copy=True)
    # case temperature after 10 s (bench mode)
    s4 = _swarm(n, "bench", dt, seed, lanes)
    s4.step(_steps(thermal_s, dt))
    tc = np.array(s4.T_case, copy=True).max(axis=1)
    return Figures(lift, amp, tc, pos, open_loop)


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
    err["open_loop_position_m"] = float(np.max(np.linalg.norm(a.open_loop - b.open_loop, axis=1)))
    return {"dt": dt, "n": n, "errors": err, "bounds": dict(BOUNDS), "within": ok, "passes": all(ok.values()),
            "lift_N": float(np.mean(b.lift)), "amplitude_rad": float(np.mean(b.amplitude)),
            "case_temp_C": float(np.mean(b.case_temp)), "rise_2s_m": float(np.mean(b.open_loop[:, 2] - 1.0)),
            "hover_offset_m": float(np.max(np.linalg.norm(b.position - [0.0, 0.0, 1.0], axis=1)))}
