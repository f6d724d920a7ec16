"""Speed of the PettingZoo environment (fwmav_swarm.envs.pollination_v0): environment steps per second,
agent-steps per second and the engine's share of the step time, for the default pollination scenario
and large_field.

    python benchmarks/bench_env.py                 # table, and rewrites its section of docs/performance.md
    python benchmarks/bench_env.py --json          # results as JSON on stdout only
    python benchmarks/bench_env.py --steps 40      # fewer measured steps (quicker, noisier)
    python benchmarks/bench_env.py --profile       # also the cProfile top functions of the measured steps

Set-up: `parallel_env(scenario)`, waypoint actions that hold every vehicle 1 m above its start spot
(so the whole swarm flies, as it does during training), `--warmup` steps (take-off) untimed, then
`--steps` timed `env.step` calls. One environment step = one control period (a wing beat, 145
substeps of 0.29985 ms at the default substep) for every vehicle. engine share = wall time inside `Swarm.step_sampled` (the one batched C++
call, `PeriodStepper.engine_s`) / wall time of `env.step`; Python overhead per step = the rest
(actions -> commands, controller, sensing, task model, observations, dicts). The calibration (once
per vehicle set, kept in build/bench-env/ between runs) is done before timing.
"""
from __future__ import annotations

import argparse
import cProfile
import datetime as _dt
import io
import json
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_sections import write_section  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
CACHE = ROOT / "build" / "bench-env"     # calibrations kept between runs (build/ is not tracked)
SCENARIOS = ("pollination", "large_field")


def hold_actions(env) -> dict:
    """Waypoint actions that put each vehicle's target 1 m above its start spot."""
    st = env.stepper
    tgt = st.home + np.array([0.0, 0.0, 1.0])
    m = env.mapper
    a = 2.0 * (tgt - m.lo) / (m.hi - m.lo) - 1.0
    return {ag: a[i].astype(np.float32) for i, ag in enumerate(env.possible_agents)}


def calibration(name: str, log):
    """The scenario's calibration, cached in CACHE/<scenario>/calibration.yaml between benchmark runs
    (pollination.stepper.calibrate reuses it only for the same vehicle, variation seed, count and procedure)."""
    from fwmav_swarm.pollination.stepper import calibrate, save_calibration
    from fwmav_swarm.pollination.scenario import load_scenario

    scn = load_scenario(name)
    d = CACHE / scn.name
    d.mkdir(parents=True, exist_ok=True)
    c = calibrate(scn, scn.load_vehicle(), d, False, log)
    save_calibration(c, d / "calibration.yaml")
    return c


def measure(name: str, steps: int, warmup: int, profile: bool, log) -> dict:
    from fwmav_swarm.envs import pollination_v0

    t0 = time.perf_counter()
    calib = calibration(name, log)
    env = pollination_v0.parallel_env(name, max_cycles=warmup + steps + 1, overrides={"control.action_mode": "waypoint"},
                                      calibration=calib)
    t_cal = time.perf_counter() - t0
    env.reset(seed=0)
    acts = hold_actions(env)
    n = len(env.possible_agents)
    log(f"{name}: {n} vehicles, {env.stepper.flowers.n} flowers, calibration + set-up {t_cal:.1f} s; warm-up {warmup} steps ...")
    for _ in range(warmup):
        env.step({a: acts[a] for a in env.agents})
    st = env.stepper
    e0, c0 = st.engine_s, st.engine_calls
    prof = cProfile.Profile() if profile else None
    agent_steps = 0
    t_step = 0.0
    for _ in range(steps):
        live = len(env.agents)
        a = {x: acts[x] for x in env.agents}
        if prof is not None:
            prof.enable()
        ts = time.perf_counter()
        env.step(a)
        t_step += time.perf_counter() - ts
        if prof is not None:
            prof.disable()
        agent_steps += live
    engine = st.engine_s - e0
    r = {"scenario": name, "env": "parallel", "fidelity": "full", "num_envs": 1, "n_agents": n,
         "n_vehicles": n, "n_flowers": st.flowers.n, "steps": steps,
         "substeps_per_step": st.substeps, "engine_calls_per_step": (st.engine_calls - c0) / steps,
         "wall_s": t_step, "env_steps_per_s": steps / t_step, "agent_steps_per_s": agent_steps / t_step,
         "engine_s": engine, "engine_share": engine / t_step,
         "python_ms_per_step": 1e3 * (t_step - engine) / steps, "engine_ms_per_step": 1e3 * engine / steps,
         "realtime_factor": steps * st.control_dt / t_step, "alive_at_end": len(env.agents),
         "threads": env.scenario.simulation.threads}
    if prof is not None:
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(12)
        r["profile"] = s.getvalue()
    env.close()
    return r


def measure_vec(name: str, fidelity: str, E: int, steps: int, warmup: int, log, workers: int = 1) -> dict:
    """The vectorised env (fwmav_swarm.envs.vector): E copies, every vehicle holding 1 m above its start;
    workers > 1: the copies spread over that many processes (fwmav_swarm.envs.sharded)."""
    from fwmav_swarm.envs.sharded import ShardedVecPollinationEnv
    from fwmav_swarm.envs.vector import VecPollinationEnv

    t0 = time.perf_counter()
    calib = calibration(name, log)
    kw = dict(num_envs=E, max_cycles=warmup + steps + 1, calibration=calib,
              overrides={"control.action_mode": "waypoint", "simulation.fidelity": fidelity})
    venv = VecPollinationEnv(name, **kw) if workers == 1 else ShardedVecPollinationEnv(name, workers=workers, **kw)
    try:
        venv.reset(seed=0)
        acts = venv.waypoint_actions(venv.homes + np.array([0.0, 0.0, 1.0]))
        N = venv.n_agents
        log(f"{name} {fidelity} E={E} workers={workers}: {E} x {N} vehicles, set-up {time.perf_counter() - t0:.1f} s; "
            f"warm-up {warmup} steps ...")
        for _ in range(warmup):
            venv.step(acts)
        e0 = venv.engine_s
        agent_steps, t_step = 0, 0.0
        for _ in range(steps):
            live = int(venv.active.sum())
            ts = time.perf_counter()
            venv.step(acts)
            t_step += time.perf_counter() - ts
            agent_steps += live
        engine = venv.engine_s - e0
        threads = venv.scenario.simulation.threads if workers == 1 else 1
    finally:
        venv.close()
    return {"scenario": name, "env": "vector", "fidelity": fidelity, "num_envs": E, "n_agents": N, "workers": workers,
            "steps": steps, "wall_s": t_step, "env_steps_per_s": steps / t_step, "agent_steps_per_s": agent_steps / t_step,
            "engine_s": engine, "engine_share": engine / t_step, "python_ms_per_step": 1e3 * (t_step - engine) / steps,
            "engine_ms_per_step": 1e3 * engine / steps, "threads": threads}


def vec_table(results) -> str:
    rows = ["| scenario | fidelity | copies E | agents (E x N) | worker processes | agent-steps/s | env steps/s (all copies) | engine ms/step | Python ms/step | engine share |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        rows.append(f"| {r['scenario']} | {r['fidelity']} | {r['num_envs']} | {r['num_envs'] * r['n_agents']} | {r['workers']} | "
                    f"{r['agent_steps_per_s']:.4g} | {r['env_steps_per_s']:.3g} | {r['engine_ms_per_step']:.3g} | "
                    f"{r['python_ms_per_step']:.3g} | {100 * r['engine_share']:.0f} % |")
    return "\n".join(rows)


def table(results) -> str:
    rows = ["| scenario | vehicles (alive at end) | env steps/s | agent-steps/s | real-time factor | engine ms/step | Python ms/step | engine share | engine calls/step | vehicle-substeps per call |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        per_call = r["n_vehicles"] * r["substeps_per_step"] / r["engine_calls_per_step"]
        rows.append(f"| {r['scenario']} | {r['n_vehicles']} ({r['alive_at_end']}) | {r['env_steps_per_s']:.3g} | {r['agent_steps_per_s']:.3g} | "
                    f"{r['realtime_factor']:.3g} | {r['engine_ms_per_step']:.3g} | {r['python_ms_per_step']:.3g} | "
                    f"{100 * r['engine_share']:.0f} % | {r['engine_calls_per_step']:.1f} | {per_call:.0f} |")
    return "\n".join(rows)


def write_vec_doc(results, command: str, load0, load1) -> str:
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    text = f"""## Vectorised environment

Measured by `benchmarks/bench_env.py` (command: `{command}`), {date}; load average
{load0[0]:.2f} / {load0[1]:.2f} / {load0[2]:.2f} at the start and {load1[0]:.2f} / {load1[1]:.2f} / {load1[2]:.2f} at the end
(1 / 5 / 15 min; the machine is shared).

Set-up: `fwmav_swarm.envs.vector.VecPollinationEnv(scenario, num_envs=E)` in waypoint mode, every
vehicle of every copy told to hold 1 m above its start spot, untimed take-off steps first, then
timed `step` calls. One step = one control period of all E copies: their E x N vehicles advanced
in ONE `step_sampled` call (full fidelity: the C++ engine; averaged: `averaged.AveragedSwarm`'s
C++ kernel, `_engine.averaged_step`). *Engine* = that call; *Python* = the rest. Batched over all
E x N agents at once: actions to commands, the PID stack and the inverse calibration (one
`Controller`; the PID loops and the Newton iteration in C++), the wind (`WindField.at_many`), the mocap frames of a
period, their schedules and the estimator's fits (one `SensorBank`: every copy's motion capture as
arrays over copies, each copy's noise from its own generator; the frames' attitude in C++), the
task model (`TaskModel(copies=E)`; the flower each vehicle is at, the contacts and the useful flowers
in C++) and the observations
(`ObservationBuilder.observe_many`; nearest flowers and neighbours, and the flower and vehicle
rows, in C++). Still once per copy: the bookkeeping of each copy's episode.

*Worker processes* W > 1: `fwmav_swarm.envs.sharded.ShardedVecPollinationEnv(scenario, num_envs=E,
workers=W)`, the copies split into W shards of about E / W, each a `VecPollinationEnv` in its own
process with one engine thread (`simulation.threads` = 1, `OMP_NUM_THREADS=1`), the arrays passed
through shared memory; the same numbers as one process, bit for bit. *Engine* there = the largest
of the workers' engine time.

{vec_table(results)}
"""
    return text


def write_doc(results, command: str, load0, load1) -> None:
    import fwmav_swarm
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    text = f"""## PettingZoo environment

Measured by `benchmarks/bench_env.py` (command: `{command}`), {date}.

Set-up: `fwmav_swarm.envs.pollination_v0.parallel_env(scenario)` in waypoint mode, every vehicle
told to hold 1 m above its start spot (the whole swarm in flight), {results[0]['steps']} timed
`env.step` calls after an untimed take-off. One step = one control period (one 23 Hz wing beat,
{results[0]['substeps_per_step']} engine substeps) for every vehicle; the engine runs all vehicles in
one batched call per step (`Swarm.step_sampled`, the 120 Hz motion-capture frames taken from its
snapshots). *Engine share* = time inside `Swarm.step_sampled` ÷ time in `env.step`; *Python ms/step*
= the rest: actions to commands, the PID controllers, sensing, the task model, the observations
(K nearest flowers and vehicles) and the per-agent dicts, all vectorised over agents. The
calibration (once per vehicle set, cached in build/bench-env/) is not timed.
Engine threads: the scenarios' `simulation.threads` (0 = all {os.cpu_count()} cores).
Python {platform.python_version()}, NumPy {np.__version__}, fwmav-swarm {fwmav_swarm.__version__ if hasattr(fwmav_swarm, '__version__') else ''};
load average {load0[0]:.2f} / {load0[1]:.2f} / {load0[2]:.2f} at the start and {load1[0]:.2f} / {load1[1]:.2f} / {load1[2]:.2f}
at the end (1 / 5 / 15 min; the machine is shared).

{table(results)}

The engine runs a call on both threads only from 2000 vehicle-substeps on (cpp/src/engine.cpp; waking
the OpenMP team costs more below): calls of fewer vehicle-substeps (last column) run on one thread.
"""
    write_section(DOC, "env", text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=100, help="timed environment steps per scenario (default 100)")
    ap.add_argument("--warmup", type=int, default=46, help="untimed steps first (take-off; default 46 = 2 s)")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), help="scenario names or files (default: pollination large_field)")
    ap.add_argument("--num-envs", type=int, nargs="*", default=[1, 8, 32, 64],
                    help="copies E of the vectorised env rows (default 1 8 32 64; none: no vectorised rows)")
    ap.add_argument("--fidelity", nargs="+", default=["full", "averaged"], choices=["full", "averaged"],
                    help="fidelity levels of the vectorised rows (default both)")
    ap.add_argument("--vec-scenario", default="pollination", help="scenario of the vectorised rows (default pollination)")
    ap.add_argument("--vec-steps", type=int, default=None,
                    help="timed steps per vectorised row (default: max(3, 400 / E) full, max(30, 6000 / E) averaged)")
    ap.add_argument("--vec-warmup", type=int, default=12, help="untimed steps per vectorised row (default 12)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                    help="worker processes of the vectorised rows: 1 = VecPollinationEnv in this process, W > 1 = "
                         "ShardedVecPollinationEnv over W processes (rows with E >= W; default 1 2)")
    ap.add_argument("--no-parallel", action="store_true", help="skip the PettingZoo rows (only the vectorised ones)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON only (docs/performance.md untouched)")
    ap.add_argument("--profile", action="store_true", help="print the cProfile top functions of the timed steps")
    a = ap.parse_args(argv)
    if a.steps < 1 or a.warmup < 0:
        ap.error("--steps must be >= 1 and --warmup >= 0")
    log = (lambda *x: print(*x, file=sys.stderr, flush=True))
    if any(e < 1 for e in a.num_envs) or (a.vec_steps is not None and a.vec_steps < 1) or a.vec_warmup < 0:
        ap.error("--num-envs values and --vec-steps must be >= 1, --vec-warmup >= 0")
    if any(w < 1 for w in a.workers):
        ap.error("--workers values must be >= 1")
    load0 = os.getloadavg()
    results = [] if a.no_parallel else [measure(s, a.steps, a.warmup, a.profile, log) for s in a.scenarios]
    load1 = os.getloadavg()
    vec = []
    for fid in a.fidelity:
        for E in a.num_envs:
            st = a.vec_steps or (max(3, 400 // E) if fid == "full" else max(30, 6000 // E))
            for w in a.workers:
                if w <= E:
                    vec.append(measure_vec(a.vec_scenario, fid, E, st, a.vec_warmup, log, workers=w))
    load2 = os.getloadavg()
    if a.json:
        print(json.dumps({"results": [{k: v for k, v in r.items() if k != "profile"} for r in results + vec]}, indent=1))
        return 0
    if vec:
        print(vec_table(vec))
    if not results:
        cmd = "python benchmarks/bench_env.py" + "".join(f" {x}" for x in (argv if argv is not None else sys.argv[1:]))
        write_section(DOC, "env-vector", write_vec_doc(vec, cmd, load1, load2))
        print(f"\nwrote its section of {DOC.relative_to(ROOT)}")
        return 0
    print(table(results))
    for r in results:
        if "profile" in r:
            print(f"\n--- profile: {r['scenario']}\n{r['profile']}")
    cmd = "python benchmarks/bench_env.py" + "".join(f" {x}" for x in (argv if argv is not None else sys.argv[1:]))
    write_doc(results, cmd, load0, load1)
    if vec:
        write_section(DOC, "env-vector", write_vec_doc(vec, cmd, load1, load2))
    print(f"\nwrote its section of {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
