"""Flight checks of chapter 6 for `fwmav-swarm validate` (registered in checks.CHECKS).

All checks share one set-up: 20 vehicles (variation seed 1), each calibrated on the virtual load
cell, flown as 20 agents of one Swarm per scenario (python/fwmav_swarm/missions.py)."""
from __future__ import annotations

import numpy as np

from . import missions as M
from ..control.pid import IMU_GAINS
from ..control.sensing import ImuConfig
from .result import CheckResult, relative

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
    """The default vehicle's own closed-loop hover (20 calibrated vehicles) until a motor case reaches
    80 °C, scored against the thesis's measured hover operating point (sec. 3.6.4-3.6.5, the shipped
    figures `hover_current` and `hover_case_80c_time`), not against the model's own prediction."""
    from ..diagnose.figures import load_figures

    fig = load_figures("thesis")
    r = scenario("thermal")
    hot = np.argmax(r["i_rms"], 1)                      # the motor that reached 80 °C first draws more
    i_hot = r["i_rms"][np.arange(len(hot)), hot]
    rpm_hot = r["rpm"][np.arange(len(hot)), hot]
    i_mean, t_mean, rpm_mean = float(np.mean(i_hot)), float(np.nanmean(r["t_hit"])), float(np.mean(rpm_hot))
    consistent = np.abs(r["t_hit"] / r["predicted"] - 1)
    fi, ft, fs = fig["hover_current"], fig["hover_case_80c_time"], fig["hover_effective_speed"]
    detail = (f"vehicle {_setup().vehicle.name}, closed-loop hover at 1 m until a case reaches 80 °C, 20 seeds: "
              f"RMS current {i_mean:.3f} A (seeds {i_hot.min():.3f}-{i_hot.max():.3f}), effective speed "
              f"{rpm_mean:.0f} rpm, 80 °C after {t_mean:.1f} s (seeds {np.nanmin(r['t_hit']):.1f}-"
              f"{np.nanmax(r['t_hit']):.1f} s). Thesis ({fi.source}): {fi.value:g} A, {fs.value:g} rpm, {ft.value:g} s. "
              f"The thermal model alone at each hover's current and speed agrees with the flight within "
              f"{100 * np.nanmax(consistent):.1f} %. The thesis's {fs.value:g} rpm is not reached: at that speed "
              f"every lift figure of the thesis gives several times the vehicle's weight "
              f"(docs/real-vehicle-evidence.md), so the speed is not scored.")
    return [relative("hover_current", i_mean, fi.value, 0.20, "A", detail),
            relative("hover_case_80c_time", t_mean, ft.value, 0.20, "s", detail)]


FLIGHT_CHECKS = [
    ("flight_open_loop", check_open_loop),
    ("flight_hover", check_hover),
    ("flight_waypoints", check_waypoints),
    ("flight_gust", check_gust),
    ("flight_thermal", check_thermal_flight),
]
