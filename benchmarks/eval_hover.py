#!/usr/bin/env python3
"""Does a wrench-mode policy HOVER? 10 s episodes on the `hover` scenario at full fidelity on seeds
10000-10009 (not used in training), for the trained policy, uniform random actions and the zero
action (F_z = weight, no torque: the uncontrolled, open-loop unstable vehicle).

    python benchmarks/eval_hover.py                              # the shipped policy
    python benchmarks/eval_hover.py --json                       # {"policy", "fidelity", "scenario", "seeds", "hovered", "n_hovered", "definition", ...}
    python benchmarks/eval_hover.py --policy runs/x/model.zip --fidelity averaged

Definition of "hovered" (judged on the TRUE engine state, every control period; fixed before the
evaluation was run): the vehicle starts resting on the pad (the scenario's placement), and over the
whole episode of 230 control periods (10 s at 23 Hz)
  1. it never ends: no crash, divergence or burn-out (task status stays alive for all 230 periods),
  2. from t = TAKEOFF_S (2 s) on, its CoM is at every period at least MIN_HEIGHT_M (0.3 m) above the
     ground (resting CoM height 0.15 m: a vehicle on its legs, or sliding on the ground, fails), and
  3. from t = TAKEOFF_S on, its CoM stays within MAX_DRIFT_M (1.0 m) horizontally of its start spot.
The scenario and overrides (action mode and scaling, reward weights) are those of the policy's
policy.json, except the training geofence (task.geofence_*: leaving it would end the vehicle as
"crashed"), which is dropped: here only a real crash (ground impact, divergence) or a burn-out ends
a vehicle. The evaluation fidelity, the episode length and the seeds are this script's.
Each of the three runs puts its 10 seeds in one vectorised env (one engine call per step).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

SEEDS = tuple(range(10_000, 10_010))
CYCLES = 230            # 10 s at 23 Hz
TAKEOFF_S = 2.0
MIN_HEIGHT_M = 0.3
MAX_DRIFT_M = 1.0
TRAINING_ONLY = ("task.geofence_height_m", "task.geofence_radius_m")   # dropped from the policy's overrides
SHIPPED = Path(__file__).resolve().parent.parent / "examples" / "policies" / "hover_wrench_ppo.zip"
DEFINITION = (f"over {CYCLES} control periods (10 s) from rest on the pad: no crash/divergence/burn-out; from "
              f"t = {TAKEOFF_S:g} s on, true CoM height >= {MIN_HEIGHT_M:g} m and horizontal distance from the start "
              f"spot <= {MAX_DRIFT_M:g} m at every control period")


def run(scenario, overrides, fidelity: str, policy=None, kind: str = "policy", seeds=SEEDS) -> dict:
    """One episode per seed; kind: policy (policy(obs (E, obs)) -> actions), random or zero."""
    from fwmav_swarm.envs.vector import VecPollinationEnv
    from fwmav_swarm.pollination.task import Status
    venv = VecPollinationEnv(scenario, num_envs=len(seeds), max_cycles=CYCLES, autoreset=False,
                             overrides={**overrides, "simulation.fidelity": fidelity, "simulation.threads": 1})
    obs, _ = venv.reset(seed=list(seeds))
    E, N, d = venv.num_envs, venv.n_agents, venv.action_dim
    assert N == 1, "one vehicle per copy"
    dt = venv.scenario.control_dt
    start = venv.engine.pos.copy().reshape(E, N, 3)[:, 0]
    rng = np.random.default_rng(12345)
    alive = np.ones(E, bool)
    ended_at = np.full(E, np.nan)
    status = np.zeros(E, int)
    low = np.zeros(E, bool)
    drift = np.zeros(E, bool)
    zmin = np.full(E, np.inf)
    dmax = np.zeros(E)
    tilt_max = np.zeros(E)
    zs = []
    for k in range(CYCLES):
        if kind == "random":
            A = rng.uniform(-1, 1, (E, N, d))
        elif kind == "zero":
            A = np.zeros((E, N, d))
        else:
            A = np.asarray(policy(obs.reshape(E * N, -1))).reshape(E, N, d)
        obs, rew, term, trunc, info = venv.step(A)
        t = (k + 1) * dt
        pos = venv.engine.pos.copy().reshape(E, N, 3)[:, 0]
        q = venv.engine.quat.copy().reshape(E, N, 4)[:, 0]
        st = info["status"][:, 0]
        newly = alive & term[:, 0]
        ended_at[newly] = t
        status[newly] = st[newly]
        alive &= ~term[:, 0]
        if t >= TAKEOFF_S - 1e-9:
            z = pos[:, 2]
            dh = np.hypot(*(pos[:, :2] - start[:, :2]).T)
            low |= alive & ~(z >= MIN_HEIGHT_M)
            drift |= alive & ~(dh <= MAX_DRIFT_M)
            zmin = np.where(alive, np.minimum(zmin, z), zmin)
            dmax = np.where(alive, np.maximum(dmax, dh), dmax)
        # tilt of the body z axis from the vertical: quaternion (w, x, y, z)
        w, x, y, zq = q.T
        tilt = np.degrees(np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0)))
        tilt_max = np.where(alive, np.maximum(tilt_max, tilt), tilt_max)
        zs.append(np.where(alive, pos[:, 2], np.nan))
    venv.close()
    hovered = alive & ~low & ~drift
    zs = np.array(zs)
    late = zs[int(round(TAKEOFF_S / dt)):]
    return {"hovered": [bool(h) for h in hovered], "n_hovered": int(hovered.sum()),
            "survived_10s": [bool(a) for a in alive],
            "ended_at_s": [None if np.isnan(x) else round(float(x), 3) for x in ended_at],
            "end_status": [Status(int(s)).name.lower() if not a else "alive" for s, a in zip(status, alive)],
            "min_height_m": [None if not np.isfinite(x) else round(float(x), 3) for x in zmin],
            "max_drift_m": [round(float(x), 3) if np.isfinite(z) else None for x, z in zip(dmax, zmin)],
            "max_tilt_deg": [round(float(x), 1) for x in tilt_max],
            "mean_height_after_takeoff_m": [None if np.all(np.isnan(c)) else round(float(np.nanmean(c)), 3) for c in late.T]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", type=Path, default=SHIPPED, help="stable-baselines3 PPO .zip with its policy.json (or <name>.json) beside it")
    p.add_argument("--fidelity", default="full", choices=["full", "averaged"], help="evaluation fidelity (default full)")
    p.add_argument("--no-baselines", action="store_true", help="only the policy")
    p.add_argument("--json", action="store_true", help="print one JSON dict")
    p.add_argument("--seed0", type=int, default=SEEDS[0], help=f"first of the 10 seeds (default {SEEDS[0]}; robustness checks only)")
    p.add_argument("--set", dest="extra", action="append", default=[], metavar="KEY=VALUE",
                   help="extra scenario override on top of the policy's (robustness checks only, e.g. swarm.variation.seed=7)")
    a = p.parse_args(argv)
    import torch
    torch.set_num_threads(1)
    from stable_baselines3 import PPO
    if not a.policy.is_file():
        p.error(f"--policy: {a.policy} not found (a model.zip written by examples/train_vec_ppo.py)")
    meta_path = a.policy.with_suffix(".json")
    if not meta_path.is_file():
        meta_path = a.policy.parent / "policy.json"
    try:
        meta = json.loads(meta_path.read_text())
        scenario, overrides = meta["scenario"], dict(meta["overrides"])
    except (OSError, ValueError, KeyError) as e:
        p.error(f"--policy: {meta_path} (the policy's scenario and overrides, written beside it by train_vec_ppo.py) "
                f"is missing or not such a file ({e})")
    # the training geofence ends a vehicle that leaves it as "crashed": here only a physical crash
    # (ground impact, divergence) or a burn-out ends a vehicle; leaving is judged by the definition
    dropped = {k: overrides.pop(k) for k in TRAINING_ONLY if k in overrides}
    from fwmav_swarm.pollination.scenario import parse_override
    try:
        overrides.update(dict(parse_override(x) for x in a.extra))
    except ValueError as e:
        p.error(f"--set: {e}")
    seeds = list(range(a.seed0, a.seed0 + 10))
    if overrides.get("control.action_mode") != "wrench":
        print(f"warning: the policy's action mode is {overrides.get('control.action_mode')!r}, not wrench", file=sys.stderr)
    model = PPO.load(str(a.policy), device="cpu")
    t0 = time.perf_counter()
    res = {"policy": str(a.policy), "fidelity": a.fidelity, "scenario": scenario, "overrides": overrides,
           "dropped_overrides": dropped, "extra_overrides": a.extra, "seeds": seeds, "definition": DEFINITION}
    pr = run(scenario, overrides, a.fidelity, lambda o: model.predict(o, deterministic=True)[0], seeds=seeds)
    res.update({"hovered": pr["hovered"], "n_hovered": pr["n_hovered"], "details": pr})
    if not a.no_baselines:
        res["baselines"] = {k: run(scenario, overrides, a.fidelity, kind=k, seeds=seeds) for k in ("zero", "random")}
    res["wall_s"] = round(time.perf_counter() - t0, 1)
    if a.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"policy {a.policy} ({scenario}, wrench mode), fidelity {a.fidelity}, seeds {seeds[0]}-{seeds[-1]}")
    print(f"hovered = {DEFINITION}\n")
    rows = [("policy", pr)] + ([(f"{k} action", v) for k, v in res["baselines"].items()] if not a.no_baselines else [])
    for name, r in rows:
        print(f"--- {name}: hovered {r['n_hovered']} / {len(seeds)}")
        print("seed   hovered  end           ended_at_s  min_z_m  max_drift_m  max_tilt_deg  mean_z_m")
        for i, s in enumerate(seeds):
            print(f"{s}  {str(r['hovered'][i]):7s}  {r['end_status'][i]:12s}  {str(r['ended_at_s'][i]):10s}  "
                  f"{str(r['min_height_m'][i]):7s}  {str(r['max_drift_m'][i]):11s}  {r['max_tilt_deg'][i]:12.1f}  "
                  f"{r['mean_height_after_takeoff_m'][i]}")
        print()
    print(f"wall {res['wall_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
