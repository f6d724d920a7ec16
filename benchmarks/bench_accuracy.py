"""Accuracy of the engine's numerics against the same engine at a quarter of the step, and its speed,
side by side for candidate substeps (issue 14; the definition is fwmav_swarm.checks.accuracy).

    python benchmarks/bench_accuracy.py            # table, and writes docs/performance.md
    python benchmarks/bench_accuracy.py --json     # {"results": [...]} on stdout only

Per candidate dt: the four errors of checks.accuracy.compare (8 vehicles with sampled motor
spreads; the position one under the closed-loop hover, the open-loop one reported beside it) and
the engine's speed at N = 1000, 2 threads, default lanes (best of 3
runs of 0.1 s simulated; the machine is shared), as vehicle-substeps/s and real-time factor.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import fwmav_swarm as fs
from fwmav_swarm.checks.accuracy import BOUNDS, FREQ, compare

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_sections import write_section  # noqa: E402

# round numbers, and beside them the substeps that make a control period (round(1 / (f dt)) substeps,
# as the accuracy test's hover counts them) exactly one wing beat at checks.accuracy.FREQ (23 Hz), as
# a scenario's substeps are (1 / (control_rate_hz substeps)): with those, every beat meets the same
# substep phases and the integration error of each beat adds up, where with the round numbers the
# phases shift from beat to beat and partly cancel (docs/performance.md, "What moves the flight figures")
CANDIDATES = (2.0e-4, 1.0 / (FREQ * 217), 3.0e-4, 1.0 / (FREQ * 145), 4.0e-4, 1.0 / (FREQ * 109), 5.0e-4, 8.0e-4)
ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
N_SPEED = 1000


def speed(dt: float, n: int = N_SPEED, threads: int = 2, repeats: int = 3) -> dict:
    s = fs.Swarm(fs.Vehicle.load(), n=n, mode="free", dt=dt, threads=threads)
    k = max(1, int(round(0.1 / dt)))
    best = float("inf")
    for _ in range(repeats):
        p = np.zeros((n, 3))
        p[:, 2] = 1.0
        s.reset(positions=p)
        s.set_drive(vpp=2.0, vb=2.5, freq=23.0)
        t0 = time.perf_counter()
        s.step(k)
        best = min(best, time.perf_counter() - t0)
    vs = n * k / best
    return {"vehicle_substeps_per_s": vs, "realtime_factor": k * dt / best, "lanes": s.lanes}


def substeps_per_period(dt: float) -> int:
    """Substeps of the accuracy test's control period at dt (checks.accuracy.hover_position)."""
    return int(round(1.0 / (FREQ * dt)))


def beat_synchronous(dt: float) -> bool:
    """Whether that control period is one wing beat (to 1e-9 relative)."""
    return abs(substeps_per_period(dt) * dt * FREQ - 1.0) < 1e-9


def run(log=print) -> list[dict]:
    out = []
    for dt in CANDIDATES:
        r = compare(dt)
        r.update(speed(dt))
        r["substeps_per_period"] = substeps_per_period(dt)
        r["beat_synchronous"] = beat_synchronous(dt)
        out.append(r)
        e = r["errors"]
        log(f"  dt = {dt * 1e3:g} ms: lift {e['lift_rel']:.2e}, amplitude {e['amplitude_rel']:.2e}, case "
            f"{e['case_temp_K']:.2e} K, position {e['position_m'] * 1e3:.3g} mm (open loop "
            f"{e['open_loop_position_m'] * 1e3:.3g} mm) -> "
            f"{'passes' if r['passes'] else 'fails'}; hover {r['hover_offset_m'] * 1e3:.0f} mm off its set point; "
            f"{r['realtime_factor']:.3g}x real time at N = {N_SPEED}")
    return out


def table(rows) -> str:
    mark = lambda r, k, s: f"{s}{'' if r['within'][k] else ' ✗'}"
    lines = ["| dt [ms] | control period | mean lift, 10 beats | flap amplitude | case temp. after 10 s | "
             "position after 2 s, hover | (hover's distance from its set point) | (position after 2 s, open loop) | "
             "passes | vehicle-substeps/s (N = 1000, 2 threads) | real-time factor |",
             "|---:|---|---:|---:|---:|---:|---:|---:|:---:|---:|---:|",
             f"| bound | | {BOUNDS['lift_rel'] * 100:g} % | {BOUNDS['amplitude_rel'] * 100:g} % | {BOUNDS['case_temp_K']:g} K | "
             f"{BOUNDS['position_m'] * 1e3:g} mm | (none) | (none) | | | |"]
    for r in rows:
        e = r["errors"]
        lift = f"{e['lift_rel'] * 100:.3f} %"
        amp = f"{e['amplitude_rel'] * 100:.3f} %"
        tc = f"{e['case_temp_K']:.4f} K"
        pos = f"{e['position_m'] * 1e3:.3g} mm"
        ol = f"{e['open_loop_position_m'] * 1e3:.3g} mm"
        n = r["substeps_per_period"]
        per = f"{n} substeps, " + ("one beat" if r["beat_synchronous"] else
                                   f"{(n * r['dt'] * FREQ - 1.0) * 100:+.2f} % of a beat")
        lines.append(f"| {r['dt'] * 1e3:.5g} | {per} | {mark(r, 'lift_rel', lift)} | {mark(r, 'amplitude_rel', amp)} | "
                     f"{mark(r, 'case_temp_K', tc)} | {mark(r, 'position_m', pos)} | {r['hover_offset_m'] * 1e3:.0f} mm | {ol} | {'yes' if r['passes'] else 'no'} | "
                     f"{r['vehicle_substeps_per_s']:.3g} | {r['realtime_factor']:.3g} |")
    return "\n".join(lines)


def verdict(rows) -> str:
    passing = [r["dt"] for r in rows if r["passes"]]
    pos = {r["dt"]: r["errors"]["position_m"] for r in rows if not r["beat_synchronous"]}
    dts = sorted(pos)
    orders = ", ".join(f"{np.log(pos[b] / pos[a]) / np.log(b / a):.1f} between {a * 1e3:g} and {b * 1e3:g} ms"
                       for a, b in zip(dts, dts[1:]))
    sync = [r["dt"] for r in rows if r["passes"] and r["beat_synchronous"]]
    head = (f"**The largest passing candidate is {max(passing) * 1e3:.5g} ms**" if passing else
            "**No candidate passes**")
    head += (f"; **the largest passing one whose control period is one wing beat is {max(sync) * 1e3:.5g} ms**"
             if sync else "; no candidate whose control period is one wing beat passes")
    return (head + f" (the hover's position error, over the round-number candidates, converges with an observed "
            f"order of {orders}; the default substep is {fs.DEFAULT_DT * 1e3:g} ms).")


def write_doc(rows, load0, load1) -> None:
    ref = rows[0]
    text = f"""## Accuracy of the substep (issue 14)

Measured by `benchmarks/bench_accuracy.py`, {_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')};
load average {load0[0]:.2f} at the start, {load1[0]:.2f} at the end (the machine is shared: the
speed columns are the best of 3 short runs).

Definition (`fwmav_swarm.checks.accuracy`, also `tests/test_accuracy.py`): 8 vehicles (the default
vehicle with sampled motor spreads) from bench_engine.py's start state, each run at dt and at
dt / 4 with the same engine; per vehicle the error of the mean lift over 10 wing beats (both wings'
vertical aerodynamic force), of the flap amplitude over the 10th beat, of the hotter case
temperature after 10 s (body clamped: an uncontrolled vehicle does not stay aloft for 10 s) and of
the body position after 2 s of free flight under the closed-loop PID hover of chapter 6 (true state
as the measurement, voltage drive, control updates at the same instants in both runs; why not the
uncontrolled vehicle: "Why the position figure is flown closed loop" below); the worst vehicle is
shown. The open-loop position error is reported in brackets, without a bound, and so is the hover's
distance from its set point (0, 0, 1 m) after 2 s in the run at dt / 4. The control period is
round(1 / (23 Hz dt)) substeps: for the round-number candidates it is not a whole wing beat, so the
updates drift through the stroke and the substeps meet other stroke phases in each beat; the
candidates 1 / (23 Hz n) make it one beat, as a scenario's substep does (docs/performance.md, "What moves the flight
figures"). Reference values
(at {ref['dt'] / 4 * 1e3:g} ms): lift {ref['lift_N'] * 1e3:.2f} mN, amplitude {ref['amplitude_rad']:.3f} rad, case
{ref['case_temp_C']:.2f} °C; hover within {ref['hover_offset_m'] * 1e3:.0f} mm of its set point after 2 s; the
uncontrolled vehicle rises {ref['rise_2s_m']:.2f} m in 2 s and tumbles.

{table(rows)}

✗ = outside its bound. {verdict(rows)}
"""
    write_section(DOC, "accuracy", text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    log = (lambda *x: print(*x, file=sys.stderr)) if a.json else print
    load0 = os.getloadavg()
    rows = run(log)
    if a.json:
        print(json.dumps({"results": rows}, indent=1))
        return 0
    print(table(rows))
    write_doc(rows, load0, os.getloadavg())
    print(f"wrote {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
