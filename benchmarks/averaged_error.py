"""Error of `simulation.fidelity: averaged` against the full engine (docs/model.md, "Averaged fidelity").

    python benchmarks/averaged_error.py            # table (a few minutes on 2 cores)
    python benchmarks/averaged_error.py --json     # the numbers as JSON

Three measurements on the `hover` scenario's vehicles (each with its own motor variation and
calibration, `--vehicles` of them):
1. Mean force: `--commands` random drive commands per vehicle (V_pp per wing between 35 % and 100 % of
   the top of the calibrated range, common V_b in 2.35-2.65 V), the full engine's stroke-averaged
   wrench on the load cell (control.calibration.measure_commands, startup discarded, 38 strokes)
   against the averaged model's (averaged.map_wrench): F_z error in % of the weight, torque errors.
2. Attitude response to a step command: the PID stack holds (2, 2, 1) m for 3 s, then the waypoint
   target steps by +0.5 m in x; the true pitch angle over the next 2 s at both fidelities (same seed,
   same actions): peak pitch, its time, and the rms difference of the two pitch traces.
3. Time to 80 C: the vehicles hover at (2, 2, 1) m until the case reaches the burn-out limit
   (task.burnout_case_c = 80 C; at most `--max-time` s): the time at both fidelities.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def _envs(n: int, max_cycles: int):
    from fwmav_swarm.envs import pollination_v0
    ov = {"swarm.n_vehicles": n, "simulation.threads": 0}
    full = pollination_v0.parallel_env("hover", max_cycles=max_cycles, overrides=ov)
    av = pollination_v0.parallel_env("hover", max_cycles=max_cycles, calibration=full.calibration,
                                     overrides={**ov, "simulation.fidelity": "averaged"})
    return full, av


def _target(env, xyz) -> np.ndarray:
    m = env.mapper
    return (2.0 * (np.asarray(xyz, float) - m.lo) / (m.hi - m.lo) - 1.0).astype(np.float32)


def mean_force(n: int, per: int, seed: int) -> dict:
    from fwmav_swarm.averaged import cached_model, map_wrench
    from fwmav_swarm.control.calibration import measure_commands
    full, _ = _envs(n, 10)
    c = full.calibration
    model = cached_model(full.vehicle, c)
    rng = np.random.default_rng(seed)
    own = np.repeat(np.arange(n), per)
    sub = c.subset(own)
    lo, hi = sub.vpp_range[:, :, 0], sub.vpp_range[:, :, 1]
    vpp = rng.uniform(0.35, 1.0, (own.size, 2)) * hi
    vb = np.repeat(rng.uniform(2.35, 2.65, (own.size, 1)), 2, 1)
    meas = measure_commands(full.vehicle, c, vpp, vb, indices=own)
    pred = map_wrench(sub, vpp, vb, model.low_exponent[own])
    inside = np.all(vpp >= lo, 1)
    err = pred - meas
    fz = 100 * err[:, 0] / c.weight
    out = {"weight_N": c.weight, "commands": int(own.size), "inside_range": int(inside.sum()),
           "fz_err_pct_weight_max": float(np.abs(fz).max()), "fz_err_pct_weight_mean": float(fz.mean()),
           "fz_err_pct_weight_rms": float(np.sqrt(np.mean(fz ** 2))),
           "tau_x_err_uNm_max": float(1e6 * np.abs(err[:, 1]).max()), "tau_y_err_uNm_max": float(1e6 * np.abs(err[:, 2]).max()),
           "tau_x_range_uNm": float(1e6 * np.abs(meas[:, 1]).max()), "tau_y_range_uNm": float(1e6 * np.abs(meas[:, 2]).max()),
           "low_exponent": [float(x) for x in model.low_exponent]}
    if inside.any():
        out["fz_err_pct_weight_max_inside"] = float(np.abs(fz[inside]).max())
    return out


def _pitch(q):
    from fwmav_swarm.swarm import euler_zyx
    return euler_zyx(q)[:, 1]


def step_response(n: int) -> dict:
    cdt = 1 / 23.0
    k_hold, k_step = int(round(3.0 / cdt)), int(round(2.0 / cdt))
    res = {}
    traces = {}
    for name, env in zip(("full", "averaged"), _envs(n, k_hold + k_step + 2)):
        env.reset(seed=0)
        a0 = _target(env, [2.0, 2.0, 1.0])
        a1 = _target(env, [2.5, 2.0, 1.0])
        for _ in range(k_hold):
            env.step({a: a0 for a in env.agents})
        tr = []
        for _ in range(k_step):
            env.step({a: a1 for a in env.agents})
            tr.append(_pitch(env.stepper.swarm.quat).copy())
        traces[name] = np.degrees(np.array(tr))      # (K, N)
        x = env.stepper.swarm.pos[:, 0].copy()
        res[name] = {"x_after_2s_m": [float(v) for v in x]}
    t = (np.arange(k_step) + 1) * cdt
    for name, tr in traces.items():
        i = np.argmax(np.abs(tr), axis=0)
        res[name].update({"peak_pitch_deg": [float(tr[j, k]) for k, j in enumerate(i)],
                          "peak_time_s": [float(t[j]) for j in i]})
    d = traces["averaged"] - traces["full"]
    res["pitch_rms_diff_deg"] = [float(x) for x in np.sqrt(np.mean(d ** 2, axis=0))]
    return res


def time_to_limit(n: int, max_time: float) -> dict:
    cdt = 1 / 23.0
    K = int(round(max_time / cdt))
    out = {}
    for name, env in zip(("full", "averaged"), _envs(n, K + 1)):
        t0 = time.perf_counter()
        env.reset(seed=0)
        a0 = _target(env, [2.0, 2.0, 1.0])
        done = {}
        for k in range(K):
            if not env.agents:
                break
            _, _, term, _, info = env.step({a: a0 for a in env.agents})
            for a, t in term.items():
                if t:
                    done[a] = ((k + 1) * cdt, info[a]["status"])
        times = [done.get(a, (None, None)) for a in env.possible_agents]
        out[name] = {"time_to_limit_s": [x[0] for x in times], "status": [x[1] for x in times],
                     "wall_s": time.perf_counter() - t0}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--vehicles", type=int, default=4, help="vehicles (each its own variation; default 4)")
    ap.add_argument("--commands", type=int, default=12, help="random commands per vehicle for the mean force (default 12)")
    ap.add_argument("--max-time", type=float, default=400.0, help="[s] longest hover of the 80 C measurement (default 400)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    a = ap.parse_args(argv)
    if a.vehicles < 1 or a.commands < 1 or a.max_time <= 0:
        ap.error("--vehicles and --commands must be >= 1, --max-time > 0")
    load0 = os.getloadavg()
    r = {"vehicles": a.vehicles, "mean_force": mean_force(a.vehicles, a.commands, 1),
         "step_response": step_response(a.vehicles), "time_to_80c": time_to_limit(a.vehicles, a.max_time),
         "load_average": [load0, os.getloadavg()]}
    if a.json:
        print(json.dumps(r, indent=1))
        return 0
    mf, sr, tl = r["mean_force"], r["step_response"], r["time_to_80c"]
    print(f"mean force, {mf['commands']} commands ({mf['inside_range']} inside the calibrated range): F_z error "
          f"max {mf['fz_err_pct_weight_max']:.2f} %, rms {mf['fz_err_pct_weight_rms']:.2f} %, mean {mf['fz_err_pct_weight_mean']:+.2f} % "
          f"of the weight; tau_x max {mf['tau_x_err_uNm_max']:.1f} uN m (of {mf['tau_x_range_uNm']:.0f}), "
          f"tau_y max {mf['tau_y_err_uNm_max']:.1f} uN m (of {mf['tau_y_range_uNm']:.0f})")
    for i in range(a.vehicles):
        print(f"vehicle {i}: step +0.5 m in x: peak pitch full {sr['full']['peak_pitch_deg'][i]:+.1f} deg at "
              f"{sr['full']['peak_time_s'][i]:.2f} s, averaged {sr['averaged']['peak_pitch_deg'][i]:+.1f} deg at "
              f"{sr['averaged']['peak_time_s'][i]:.2f} s, rms difference {sr['pitch_rms_diff_deg'][i]:.2f} deg; "
              f"time to 80 C full {tl['full']['time_to_limit_s'][i]} s, averaged {tl['averaged']['time_to_limit_s'][i]} s")
    print(f"load average {load0[0]:.2f} at the start, {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
