"""Flight checks of chapter 6 for `fwmav-swarm validate` (registered in checks.CHECKS).

All checks share one set-up: 20 vehicles (variation seed 1), each calibrated on the virtual load
cell, flown as 20 agents of one Swarm per scenario (python/fwmav_swarm/missions.py)."""
from __future__ import annotations

import numpy as np

from . import missions as M
from ..control.pid import IMU_GAINS
from ..control.sensing import ImuConfig
from .result import CheckResult

N_SEEDS = 20
_CACHE: dict = {}


def _setup(n: int = N_SEEDS, seed: int = 1) -> M.Setup:
    key = (n, seed)
    if key not in _CACHE:
        _CACHE[key] = M.setup(n, seed=seed)
    return _CACHE[key]


def scenario(name: str) -> dict:
    """Raw result of one scenario, run once per process (shared by validate and the tests)."""
    if name not in _CACHE:
        if name == "open_loop":
            _CACHE[name] = M.open_loop_fall(_setup())
        elif name == "hover":
            _CACHE[name] = M.hover(_setup(), seconds=30.0, settle=3.0, gust=None)
        elif name == "waypoints":
            _CACHE[name] = M.waypoints(_setup())
        elif name == "gust":
            _CACHE[name] = M.hover(_setup(), seconds=3.0, settle=3.0, gust=0.5, gust_hold=4.0, gains=IMU_GAINS,
                                   imu=ImuConfig(enabled=True))
        elif name == "thermal":
            _CACHE[name] = M.thermal_hover(_setup(3, seed=5))
        else:
            raise ValueError(f"unknown scenario {name!r}")
    return _CACHE[name]


def check_open_loop() -> list[CheckResult]:
    r = scenario("open_loop")
    ok = bool(r["fallen"].all() and 0.5 < r["mean"] < 5.0)
    return [CheckResult("flight_open_loop_fall_time", r["mean"], 2.78, "falls within 0.5-5 s (thesis ±0.48)", "s", ok,
                        f"mean ± std over {N_SEEDS} seeds {r['mean']:.2f} ± {r['std']:.2f} s (thesis Table 6.3: "
                        f"2.78 ± 0.48 s, measured from a ground take-off; here from a release at 1 m after spin-up "
                        f"in a holder); time above the release height minus 0.25 s as in sec. 6.4; tilt > 45° after "
                        f"{r['mean_tilt']:.2f} s. All seeds fell: {bool(r['fallen'].all())}")]


def check_hover() -> list[CheckResult]:
    r = scenario("hover")
    bad = int(np.sum(r["events"] & (M.EVENT_BITS["crashed"] | M.EVENT_BITS["diverged"]) != 0))
    p, a = r["pos_rms"] * 1e3, r["att_rms"]
    d = (f"30 s after 3 s settling, mocap 120 Hz with noise and latency, {N_SEEDS} seeds: position RMS mean "
         f"{p.mean():.1f} mm, attitude RMS mean {a.mean():.2f}°; crashed/diverged {bad}")
    return [CheckResult("flight_hover_position_rms", float(p.max()), 20.0, "max over seeds ≤ 20", "mm",
                        bool(p.max() <= 20.0 and bad == 0), d),
            CheckResult("flight_hover_attitude_rms", float(a.max()), 5.0, "max over seeds ≤ 5", "deg",
                        bool(a.max() <= 5.0 and bad == 0), d)]


def check_waypoints() -> list[CheckResult]:
    r = scenario("waypoints")
    k = int(r["success"].sum())
    return [CheckResult("flight_waypoints_and_landing", float(k), float(N_SEEDS), "every seed", "seeds", k == N_SEEDS,
                        f"5 waypoints 0.5 m apart then landing; reached {r['reached'].tolist()}, crashed "
                        f"{int(r['crashed'].sum())}, done after {np.nanmean(r['t_done']):.1f} s on average")]


def check_gust() -> list[CheckResult]:
    r = scenario("gust")
    a2 = r["gust_after_2s"] * 1e3
    k = int((a2 <= 20.0).sum())
    return [CheckResult("flight_gust_0.5mps_error_after_2s", float(a2.max()), 20.0, "max over seeds ≤ 20", "mm",
                        bool(a2.max() <= 20.0),
                        f"0.5 m/s wind step (x or y), IMU gains; largest error from 2 s to 4 s after the step: mean "
                        f"{a2.mean():.1f} mm, {k}/{N_SEEDS} seeds within 20 mm; peak {r['gust_peak'].mean() * 1e3:.0f} mm "
                        f"(max {r['gust_peak'].max() * 1e3:.0f}). From 1.5 s on the error is at the noise floor of hover "
                        f"in the wind (still-air hover with these gains: largest error over 2 s about 15 mm)")]


def check_thermal_flight() -> list[CheckResult]:
    r = scenario("thermal")
    err = np.abs(r["t_hit"] / r["predicted"] - 1)
    return [CheckResult("flight_thermal_case_80C_vs_model", float(np.mean(r["t_hit"])), float(np.mean(r["predicted"])),
                        "±5 % per seed", "s", bool(np.all(err < 0.05)),
                        f"closed-loop hover until a case reaches 80 °C: {np.round(r['t_hit'], 1).tolist()} s; thermal model "
                        f"alone at each hover's RMS current {np.round(r['i_rms'].max(1), 3).tolist()} A and speed: "
                        f"{np.round(r['predicted'], 1).tolist()} s (thesis: 41 s at 0.24 A; the simulated hover draws less)")]


FLIGHT_CHECKS = [
    ("flight_open_loop", check_open_loop),
    ("flight_hover", check_hover),
    ("flight_waypoints", check_waypoints),
    ("flight_gust", check_gust),
    ("flight_thermal", check_thermal_flight),
]
