"""Throughput of the batched C++ engine and of the NumPy reference, in vehicle-substeps per second.

    python benchmarks/bench_engine.py            # table, and writes docs/performance.md
    python benchmarks/bench_engine.py --json     # {"results": [...]} on stdout only
    python benchmarks/bench_engine.py --quick    # shorter measurements (about 0.5 s each)

Set-up: the default vehicle in free flight, every vehicle starting at rest 1 m above the ground,
drive vpp = 2.0 V, vb = 2.5 V, f = 23 Hz, the default substep (fwmav_swarm.DEFAULT_DT). The C++
engine runs on 1 and 2 threads (Swarm(..., threads=1|2)), the reference (fwmav_swarm.reference)
in one process. vehicle_substeps_per_s = N x substeps / wall seconds; realtime_factor = simulated
seconds / wall seconds. At N = 1000 also lanes = 1 (one vehicle at a time) and drives at random
phases ("phases": "random"; the others "equal"), a swarm whose stoppers do not switch in step.

So that no vehicle tumbles into the ground or leaves the valid state range during a long
measurement (an inactive vehicle costs nothing and would inflate the figure), the substeps are
taken in chunks of at most CHUNK_SIM_S simulated seconds, and the swarm is put back at its start
between chunks, outside the timed region. Substeps per N are chosen from a pilot run so that each
measurement takes 0.5-5 s.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import fwmav_swarm as fs
from fwmav_swarm.reference import ReferenceSwarm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_sections import write_section  # noqa: E402

NS = (1, 10, 100, 1000, 10000)
W = fs.Swarm.MAX_LANES      # vehicles per SIMD lane group (the engine's default)
THREADS = (1, 2)
CHUNK_SIM_S = 0.25          # at most this much simulated time between resets [s]
REF_LIMIT_S = 60.0          # skip a reference measurement that would take longer than this [s]
VPP, VB, FREQ = 2.0, 2.5, 23.0
ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"


def _start_positions(n: int) -> np.ndarray:
    p = np.zeros((n, 3))
    p[:, 2] = 1.0
    return p


class _Cpp:
    def __init__(self, n: int, threads: int, dt: float, lanes: int, phases: str = "equal"):
        self.s = fs.Swarm(fs.Vehicle.load(), n=n, mode="free", dt=dt, threads=threads, lanes=lanes)
        self.n, self.dt = n, dt
        # "random": each vehicle's drive at its own phase (fixed seed), so that the vehicles of a lane
        # group reach their stoppers at different substeps, as in a swarm that is not in step
        ph = np.random.default_rng(0).uniform(0.0, 2.0 * np.pi, n) if phases == "random" else np.zeros(n)
        self.phase = np.stack([ph, ph], axis=1)
        self.reset()

    def reset(self):
        self.s.reset(positions=_start_positions(self.n))
        self.s.set_drive(vpp=VPP, vb=VB, freq=FREQ, phase=self.phase)

    def step(self, k: int):
        self.s.step(k)

    def inactive(self) -> int:
        return int(np.sum(self.s.active == 0))


class _Ref:
    def __init__(self, n: int, dt: float):
        v = fs.Vehicle.load()
        s = fs.Swarm(v, n=1, mode="free", dt=dt)
        self.r = ReferenceSwarm([s.params(0)] * n, dt)
        self.n, self.dt = n, dt
        self.reset()

    def reset(self):
        self.r.reset(positions=_start_positions(self.n))
        self.r.set_drive(vpp=VPP, vb=VB, freq=FREQ)

    def step(self, k: int):
        self.r.step(k)

    def inactive(self) -> int:
        return int(np.sum(self.r.active == 0))


def _timed_run(sim, k_total: int, chunk: int) -> tuple[float, int]:
    """Advances k_total substeps in chunks, resetting between chunks; returns (wall s, inactive)."""
    wall, cpu, done, inactive = 0.0, 0.0, 0, 0
    while done < k_total:
        k = min(chunk, k_total - done)
        sim.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        sim.step(k)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        inactive = max(inactive, sim.inactive())
        done += k
    _timed_run.cpu = cpu                                # CPU seconds of the process (all threads)
    return wall, inactive


def measure(sim, target_s: float, repeats: int = 1) -> dict:
    """Times sim over about target_s wall seconds (each repeat kept within 0.5-5 s); reports the
    fastest of `repeats` measurements (the machine may be shared) and their median."""
    chunk = max(1, int(round(CHUNK_SIM_S / sim.dt)))
    sim.reset()
    sim.step(1)                                         # warm-up (first-call overheads)
    k = 1
    while True:                                         # pilot: grow until it takes >= 0.05 s
        wall, _ = _timed_run(sim, k, chunk)
        if wall >= 0.05:
            break
        k *= 4
    per_sub = wall / k
    k_run = max(1, int(round(target_s / per_sub)))
    walls, cpus = [], []
    inactive = 0
    for _ in range(repeats):
        wall, ina = _timed_run(sim, k_run, chunk)
        if wall < 0.5:                                  # the pilot was optimistic: longer
            k_run = max(k_run + 1, int(round(k_run * 0.7 / wall)))
            walls, cpus = [], []
            wall, ina = _timed_run(sim, k_run, chunk)
        walls.append(wall)
        cpus.append(_timed_run.cpu)
        inactive = max(inactive, ina)
    wall = min(walls)                                   # the least disturbed repeat
    cpu = min(cpus)
    return {"substeps": k_run, "wall_s": wall, "wall_s_median": float(np.median(walls)),
            "repeats": len(walls), "inactive": inactive,
            "vehicle_substeps_per_s": sim.n * k_run / wall,
            "realtime_factor": k_run * sim.dt / wall,
            # per CPU-second of the process: what a core delivers when the machine is shared
            "cpu_s": cpu, "vehicle_substeps_per_cpu_s": sim.n * k_run / cpu if cpu > 0 else None}


def run(quick: bool, log=print) -> list[dict]:
    dt = fs.DEFAULT_DT
    target = 0.6 if quick else 1.2
    repeats = 1 if quick else 3
    results = []
    ref_per_sub = None       # wall seconds per vehicle-substep of the reference at the last N
    for n in NS:
        # at N = 1000 also lanes = 1 (no SIMD across vehicles) and drives at random phases
        for lanes, phases in (((W, "equal"), (1, "equal"), (W, "random")) if n == 1000 else ((W, "equal"),)):
            for th in THREADS:
                m = measure(_Cpp(n, th, dt, lanes, phases), target, repeats)
                results.append({"n": n, "impl": "cpp", "threads": th, "lanes": lanes, "dt": dt, "phases": phases, **m})
                log(f"  cpp    N={n:>5} threads={th} lanes={lanes} phases={phases}: "
                    f"{m['vehicle_substeps_per_s']:.3g} vehicle-substeps/s")
        # predicted time of the smallest reference measurement (0.5 s, or one substep if longer),
        # from the previous N and linear scaling in N
        predicted = max(0.5, ref_per_sub * n) if ref_per_sub is not None else 0.5
        m = None if predicted > REF_LIMIT_S else measure(_Ref(n, dt), target, repeats)
        if m is not None:
            ref_per_sub = m["wall_s"] / m["substeps"] / n
        if m is None:
            results.append({"n": n, "impl": "numpy", "threads": 1, "lanes": None, "dt": dt, "skipped": True,
                            "vehicle_substeps_per_s": None, "realtime_factor": None,
                            "note": f"skipped: one measurement would take more than {REF_LIMIT_S:.0f} s"})
            log(f"  numpy  N={n:>5}: skipped (> {REF_LIMIT_S:.0f} s)")
        else:
            results.append({"n": n, "impl": "numpy", "threads": 1, "lanes": None, "dt": dt, **m})
            log(f"  numpy  N={n:>5}:           {m['vehicle_substeps_per_s']:.3g} vehicle-substeps/s")
    return results


# ----------------------------------------------------------------------------------------- report
def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = (float("nan"),) * 3
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "fwmav_swarm": fs.__version__, "platform": platform.platform(),
            "date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
            "loadavg": load}


def _find(results, n, impl, threads=None, lanes=None, phases="equal"):
    for r in results:
        if r["n"] == n and r["impl"] == impl and (threads is None or r["threads"] == threads) and \
                (impl != "cpp" or (r["lanes"] == (W if lanes is None else lanes) and r.get("phases") == phases)):
            return r
    return None


def table(results) -> str:
    lines = ["| N | implementation | threads | lanes | drive phases | dt [ms] | substeps per run | wall [s], best (median) of runs | vehicle-substeps/s | real-time factor | vehicle-substeps per CPU-s |",
             "|---:|---|---:|---:|---|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        impl = "C++ engine" if r["impl"] == "cpp" else "NumPy reference"
        if r.get("skipped"):
            lines.append(f"| {r['n']} | {impl} | {r['threads']} | – | – | {r['dt'] * 1e3:g} | – | – | {r['note']} | – | – |")
            continue
        note = f" ({r['inactive']} vehicles inactive!)" if r.get("inactive") else ""
        lanes = r["lanes"] if r["lanes"] is not None else "–"
        lines.append(f"| {r['n']} | {impl} | {r['threads']} | {lanes} | {r.get('phases') or '–'} | {r['dt'] * 1e3:g} | {r['substeps']} | "
                     f"{r['wall_s']:.2f} ({r['wall_s_median']:.2f}) of {r['repeats']} | "
                     f"{r['vehicle_substeps_per_s']:.3g}{note} | {r['realtime_factor']:.3g} | "
                     f"{r['vehicle_substeps_per_cpu_s']:.3g} |")
    return "\n".join(lines)


def verdicts(results) -> list[str]:
    out = []
    c2 = _find(results, 1000, "cpp", 2)
    c1 = _find(results, 1000, "cpp", 1)
    ref = _find(results, 1000, "numpy")
    rt = c2["realtime_factor"]
    need = 1000 / fs.DEFAULT_DT
    out.append(f"- **1,000 vehicles at ≥ 1× real time (default substep {fs.DEFAULT_DT * 1e3:g} ms, 2 threads): "
               f"{'met' if rt >= 1 else 'NOT met'}.** Measured {rt:.3g}× real time "
               f"({c2['vehicle_substeps_per_s']:.3g} vehicle-substeps/s; 1× needs {need:.3g}, "
               + (f"a margin of {c2['vehicle_substeps_per_s'] / need:.3g}×" if rt >= 1 else
                  f"i.e. {need / c2['vehicle_substeps_per_s']:.3g}× more")
               + f"). On 1 thread: {c1['realtime_factor']:.3g}×.")
    if ref is None or ref.get("skipped"):
        out.append("- **C++ ≥ 20× the NumPy reference at N = 1000: not measured** (reference skipped).")
    else:
        s2 = c2["vehicle_substeps_per_s"] / ref["vehicle_substeps_per_s"]
        s1 = c1["vehicle_substeps_per_s"] / ref["vehicle_substeps_per_s"]
        out.append(f"- **C++ ≥ 20× the NumPy reference at N = 1000: {'met' if s2 >= 20 else 'NOT met'}.** "
                   f"The C++ engine on 2 threads is {s2:.3g}× the reference "
                   f"({c2['vehicle_substeps_per_s']:.3g} vs {ref['vehicle_substeps_per_s']:.3g} vehicle-substeps/s); "
                   f"on 1 thread {s1:.3g}×.")
    tsc = [(_find(results, n, "cpp", 2), _find(results, n, "cpp", 1)) for n in NS]
    sc = ", ".join(f"N={n}: {a['vehicle_substeps_per_s'] / b['vehicle_substeps_per_s']:.2f}×" for n, (a, b) in zip(NS, tsc))
    out.append(f"- Speed-up from 1 to 2 threads (lanes = {W}): {sc}.")
    l1 = _find(results, 1000, "cpp", 2, lanes=1)
    l1t = _find(results, 1000, "cpp", 1, lanes=1)
    if l1 is not None and l1t is not None:
        out.append(f"- Lanes across vehicles at N = 1000: lanes = {W} is {c2['vehicle_substeps_per_s'] / l1['vehicle_substeps_per_s']:.2f}× "
                   f"lanes = 1 on 2 threads ({l1['vehicle_substeps_per_s']:.3g} vehicle-substeps/s with lanes = 1), "
                   f"{c1['vehicle_substeps_per_s'] / l1t['vehicle_substeps_per_s']:.2f}× on 1 thread.")
    rp = _find(results, 1000, "cpp", 2, phases="random")
    if rp is not None:
        out.append(f"- Drives at random phases (a swarm not in step; N = 1000, 2 threads): "
                   f"{rp['vehicle_substeps_per_s']:.3g} vehicle-substeps/s, {rp['realtime_factor']:.3g}× real time, "
                   f"{rp['vehicle_substeps_per_s'] / c2['vehicle_substeps_per_s']:.2f}× the equal-phase figure: a lane whose "
                   f"pitch stopper switches inside a substep makes its whole lane group integrate one more RK4 segment "
                   f"(docs/performance.md).")
    return out


def write_doc(results, info, command: str) -> None:
    skipped = [r for r in results if r.get("skipped")]
    skip_txt = ("The NumPy reference was skipped at " + ", ".join(f"N = {r['n']}" for r in skipped) +
                f" because one measurement would have taken more than {REF_LIMIT_S:.0f} s.") if skipped else \
        f"The NumPy reference was measured at every N (none would have taken more than {REF_LIMIT_S:.0f} s)."
    la = info["loadavg"]
    la0 = info.get("loadavg_start", la)
    text = f"""## Engine

Measured by `benchmarks/bench_engine.py` (command: `{command}`), {info['date']}.

Set-up: the default vehicle (`Vehicle.load()`) in free flight, each vehicle starting at rest 1 m
above the ground, drive V_pp = {VPP} V, V_b = {VB} V, f = {FREQ:g} Hz, default substep
dt = {fs.DEFAULT_DT * 1e3:g} ms (RK4). `lanes`: vehicles integrated together in SIMD lanes
(`Swarm(..., lanes=...)`; {W} is the default on this CPU, 1 = one vehicle at a time, for
comparison). `drive phases`: every vehicle's drive at phase 0 (equal), or each at its own random
phase (random, N = 1000 only). `vehicle-substeps/s` = N × substeps ÷ wall seconds;
`real-time factor` = simulated seconds ÷ wall seconds; `per CPU-s` = N × substeps ÷ the process's CPU
seconds (all its threads), the figure least disturbed by other jobs on a shared machine; both from the fastest of the repeated runs
(the machine is shared, so the least disturbed run is the best estimate of the code's speed; the
median is shown beside it). Substeps are taken in chunks of at most
{CHUNK_SIM_S:g} s of simulated time, with the swarm put back at its start between chunks (outside the
timed region), so that every vehicle stays active and in flight during the measurement. The C++
engine is `Swarm(..., threads=1|2)`; the NumPy reference is `fwmav_swarm.reference.ReferenceSwarm`
(vectorised over vehicles, wings and strips; one process). The engine is built as `pip install .`
builds it: -O3, -march=native (CMake option `FWMAV_NATIVE`, on by default) and -ffp-contract=fast (fused multiply-adds; the one-lane code is vector code too, so lanes still agree bitwise). {skip_txt}

### Machine

- CPU: {info['cpu']}, {info['cores']} cores (logical CPUs seen by the OS)
- Python {info['python']}, NumPy {info['numpy']}, fwmav-swarm {info['fwmav_swarm']}, {info['platform']}
- Load average at the start of the run: {la0[0]:.2f} / {la0[1]:.2f} / {la0[2]:.2f}, at the end:
  {la[0]:.2f} / {la[1]:.2f} / {la[2]:.2f} (1 / 5 / 15 min). The machine is shared; other processes
  running at the same time lower the figures, the 2-thread ones most.

### Results

{table(results)}

### Targets (from the issue)

Targets: 1,000 vehicles at ≥ 1× real time at the default substep on this 2-core machine, and the
C++ engine ≥ 20× the NumPy reference at N = 1000.

{chr(10).join(verdicts(results))}
"""
    write_section(DOC, "engine", text, replaces_unmarked=True)   # only its own part of the file


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="print {'results': [...]} as JSON only")
    ap.add_argument("--quick", action="store_true", help="about 0.5 s per measurement")
    a = ap.parse_args(argv)
    log = (lambda *x: print(*x, file=sys.stderr)) if a.json else print
    try:
        load0 = os.getloadavg()
    except OSError:
        load0 = (float("nan"),) * 3
    results = run(a.quick, log)
    if a.json:
        keys = ("n", "impl", "threads", "lanes", "dt", "phases", "vehicle_substeps_per_s", "realtime_factor",
                "vehicle_substeps_per_cpu_s")
        print(json.dumps({"results": [{k: r.get(k) for k in keys} | ({"note": r["note"]} if r.get("skipped") else {})
                                      for r in results]}, indent=1))
        return 0
    info = machine()
    info["loadavg_start"] = load0
    print()
    print(table(results))
    print()
    print("\n".join(verdicts(results)))
    cmd = "python benchmarks/bench_engine.py" + (" --quick" if a.quick else "")
    write_doc(results, info, cmd)
    print(f"\nwrote {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
