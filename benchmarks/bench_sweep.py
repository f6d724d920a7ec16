"""Sweep throughput on Ray, in runs per minute, with 1 and 2 workers on this machine.

    python benchmarks/bench_sweep.py                 # table, and writes its section of docs/performance.md
    python benchmarks/bench_sweep.py --json          # {"results": [...]} on stdout only
    python benchmarks/bench_sweep.py --runs 16 --duration 10

Set-up: a sweep over `--runs` seeds of the shipped `hover` scenario (1 vehicle, calibrated on the
virtual load cell in each run, then `--duration` simulated seconds of PID hover; no recording, no
plots), run by `fwmav_swarm.sweep.run_sweep` on a local Ray instance started with
`num_cpus = workers` and `--max-parallel workers`, one engine thread per run. Before each timed sweep
a warm-up sweep of `workers` runs starts the worker processes and imports fwmav_swarm in them, so
the figure is the steady rate a long sweep sees. runs/min = runs / wall minutes of the timed
`run_sweep` call (scheduling, result transfer, records, table and plot included; Ray start-up
excluded and reported separately).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import fwmav_swarm
from fwmav_swarm.sweep import run_sweep, sweep_from_dict

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
SECTION = "sweep"


def _sweep(seeds, duration_s: float):
    return sweep_from_dict({
        "name": "bench_sweep", "scenario": "hover",
        "set": {"simulation.duration_s": duration_s, "simulation.threads": 1,
                "output.record": False, "output.plots": False},
        "seeds": list(seeds), "retries": 0})


def measure(workers: int, runs: int, duration_s: float, log=print) -> dict:
    import ray

    t0 = time.perf_counter()
    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, logging_level="warning")
    startup = time.perf_counter() - t0
    niceness = ray.get(ray.remote(lambda: os.nice(0)).remote())   # Ray's worker_niceness
    try:
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
            run_sweep(_sweep(range(10_000, 10_000 + workers), duration_s), Path(tmp) / "warm",
                      max_parallel=workers, progress=False, log=lambda m: None)
            t1 = time.perf_counter()
            res = run_sweep(_sweep(range(runs), duration_s), Path(tmp) / "timed", max_parallel=workers,
                            progress=False, log=lambda m: None)
            wall = time.perf_counter() - t1
    finally:
        ray.shutdown()
    if res.failed:
        raise RuntimeError(f"{res.failed} benchmark run(s) failed: {[r['error'] for r in res.records if r['error']]}")
    per_run = [r["wall_seconds"] for r in res.records]
    out = {"workers": workers, "runs": runs, "duration_s": duration_s, "wall_s": wall,
           "runs_per_min": runs / wall * 60.0, "task_wall_mean_s": sum(per_run) / len(per_run),
           "ray_startup_s": startup, "worker_niceness": niceness}
    log(f"  {workers} worker(s): {runs} runs in {wall:.1f} s = {out['runs_per_min']:.1f} runs/min "
        f"(a run takes {out['task_wall_mean_s']:.2f} s in its task; Ray start-up {startup:.1f} s)")
    return out


def table(results) -> str:
    rows = ["| workers | runs | wall [s] | runs / min | mean task wall per run [s] | speed-up vs 1 worker |",
            "|---:|---:|---:|---:|---:|---:|"]
    base = results[0]["runs_per_min"]
    for r in results:
        rows.append(f"| {r['workers']} | {r['runs']} | {r['wall_s']:.1f} | {r['runs_per_min']:.1f} | "
                    f"{r['task_wall_mean_s']:.2f} | {r['runs_per_min'] / base:.2f}x |")
    return "\n".join(rows)


def _load_note(load0, load1) -> str:
    cores = os.cpu_count() or 1
    if max(load0[0], load1[0]) <= cores:
        return ""
    return (f" The load average was above the {cores} cores: the workers shared the CPUs with other jobs, "
            f"so these figures show how busy the machine was more than how the sweep scales; rerun the "
            f"benchmark on an idle machine for that.")


def write_doc(results, command: str, load0, load1) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from doc_sections import write_section

    import ray
    r0 = results[0]
    text = f"""## Sweep throughput (Ray)

Measured by `benchmarks/bench_sweep.py` (command: `{command}`),
{_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}; Ray {ray.__version__}, fwmav-swarm
{fwmav_swarm.__version__}, Python {platform.python_version()}, {os.cpu_count()} logical CPUs.

Set-up: `fwmav-swarm sweep`'s driver (`fwmav_swarm.sweep.run_sweep`) over {r0['runs']} seeds of the
`hover` scenario (1 vehicle: load-cell calibration, then {r0['duration_s']:g} s simulated of PID hover; no
recording or plots), on a local Ray instance with `num_cpus` = workers and `--max-parallel` = workers,
one engine thread per run, after a warm-up sweep that starts the workers. runs/min = runs ÷ wall
minutes of the timed sweep (scheduling, records, table and plot included; Ray start-up, about
{sum(r['ray_startup_s'] for r in results) / len(results):.0f} s, excluded).

{table(results)}

Load average at the start: {load0[0]:.2f} / {load0[1]:.2f} / {load0[2]:.2f}, at the end: {load1[0]:.2f} /
{load1[1]:.2f} / {load1[2]:.2f} (1 / 5 / 15 min).{_load_note(load0, load1)} Ray runs its worker
processes at niceness {r0['worker_niceness']} (its default, measured in a task), so they yield the
CPUs to other processes.
"""
    write_section(DOC, SECTION, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=8, help="runs per measurement (default 8)")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated seconds per run (default 5)")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts (default 1,2)")
    ap.add_argument("--json", action="store_true", help="print {'results': [...]} as JSON only")
    a = ap.parse_args(argv)
    try:
        workers = [int(w) for w in a.workers.split(",")]
    except ValueError:
        ap.error(f"--workers: expected comma-separated integers, got {a.workers!r}")
    if a.runs < 1 or a.duration <= 0 or any(w < 1 for w in workers):
        ap.error("--runs and every --workers value must be >= 1, --duration > 0")
    log = (lambda *x: print(*x, file=sys.stderr)) if a.json else print
    load0 = os.getloadavg()
    results = [measure(w, a.runs, a.duration, log) for w in workers]
    load1 = os.getloadavg()
    if a.json:
        print(json.dumps({"results": results}, indent=1))
        return 0
    print(table(results))
    cmd = "python benchmarks/bench_sweep.py" + "".join(
        f" --{k} {v}" for k, v, d in (("runs", a.runs, 8), ("duration", a.duration, 5.0), ("workers", a.workers, "1,2"))
        if v != d)
    write_doc(results, cmd, load0, load1)
    print(f"\nwrote its section of {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
