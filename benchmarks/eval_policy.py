"""Flowers pollinated per minute of a trained policy against uniform random actions and the scripted
allocator of `fwmav-swarm run`, on seeds not used in training (docs/env.md, "A policy that learns").

    python benchmarks/eval_policy.py                                # the shipped policy, as trained
    python benchmarks/eval_policy.py --json                         # {"policy", "fidelity", "scenario", "seeds", "flowers_per_min": {...}, "burnt_out": {...}, "crashed": {...}}
    python benchmarks/eval_policy.py --policy runs/vec-ppo-x/model.zip
    python benchmarks/eval_policy.py --baselines-only --scenario hover   # random and allocator only

Each of the `--seeds` seeds (10000, 10001, ...; training uses seeds from 0) is one episode of
`--duration` simulated seconds at `--fidelity` (default full): the policy (a stable-baselines3 PPO
file from examples/train_vec_ppo.py, deterministic actions) and the random actions run in the
vectorised env (all seeds in one engine), the allocator in `pollination.stepper.PeriodStepper` as
`fwmav-swarm run` runs it. flowers per minute = flowers pollinated over all seeds / (seeds x
duration): a swarm that is down early (crashed, burnt out) scores its flowers over the whole window.
The scenario and overrides (action mode, observation options, swarm size) are those the policy was
trained with, read from the policy.json beside the model (written by train_vec_ppo.py); --scenario
and --set replace them.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

SEED0 = 10_000
SHIPPED = Path(__file__).resolve().parent.parent / "examples" / "policies" / "pollination4_velocity_ppo.zip"


def _overrides(pairs):
    from fwmav_swarm.pollination.scenario import parse_override
    return dict(parse_override(s) for s in pairs)


def run_env(scenario, overrides, seeds, cycles: int, fidelity: str, policy=None) -> tuple[int, float, dict]:
    """(flowers pollinated, simulated minutes, {"burnt_out", "crashed"}: vehicles that ended so) over one
    episode per seed in the vectorised env."""
    from fwmav_swarm.pollination.task import Status
    from fwmav_swarm.envs.vector import VecPollinationEnv
    venv = VecPollinationEnv(scenario, num_envs=len(seeds), max_cycles=cycles,
                             overrides={**overrides, "simulation.fidelity": fidelity})
    obs, _ = venv.reset(seed=list(seeds))
    E, N, d = venv.num_envs, venv.n_agents, venv.action_dim
    rng = np.random.default_rng(12345)
    done = np.zeros(E, bool)
    flowers, ended = 0, {"burnt_out": 0, "crashed": 0}
    while not done.all():
        A = rng.uniform(-1, 1, (E, N, d)) if policy is None else policy(obs.reshape(E * N, -1)).reshape(E, N, d)
        obs, _, term, _, info = venv.step(A)
        flowers += int(np.where(done, 0, info["pollinated"]).sum())
        now = term & ~done[:, None]
        ended["burnt_out"] += int(np.sum(now & (info["status"] == Status.BURNT_OUT)))
        ended["crashed"] += int(np.sum(now & ((info["status"] == Status.CRASHED) | (info["status"] == Status.DIVERGED))))
        done |= info["reset"]
    venv.close()
    return flowers, len(seeds) * cycles * venv.scenario.control_dt / 60.0, ended


def run_allocator(scenario, overrides, seeds, cycles: int, fidelity: str, calibration) -> tuple[int, float, dict]:
    """(flowers pollinated, simulated minutes, {"burnt_out", "crashed"}) of the scripted allocator, one
    episode per seed."""
    import dataclasses
    from fwmav_swarm.control.pid import Controller
    from fwmav_swarm.pollination.allocator import AllocatorParams, BaselineAllocator
    from fwmav_swarm.pollination.scenario import load_scenario
    from fwmav_swarm.pollination.stepper import PeriodStepper
    from fwmav_swarm.pollination.task import generate_flowers
    # the vehicles of every episode are the scenario's, as in the env and as `calibration` was made
    # for (without with_fixed_vehicles the variation seed would follow each episode's seed)
    base = load_scenario(scenario, {**overrides, "simulation.fidelity": fidelity,
                                    "control.policy": "baseline"}).with_fixed_vehicles()
    flowers, minutes, ended = 0, 0.0, {"burnt_out": 0, "crashed": 0}
    for s in seeds:
        scn = dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, seed=int(s)))
        if calibration.variation_seed != scn.variation_seed or calibration.n != scn.swarm.n_vehicles:
            raise ValueError(f"calibration: made for {calibration.n} vehicles of variation seed {calibration.variation_seed}, "
                             f"episode seed {s} flies {scn.swarm.n_vehicles} of variation seed {scn.variation_seed}")
        fl = generate_flowers(scn)
        st = PeriodStepper(scn, scn.load_vehicle(), calibration, fl, duration_s=cycles * scn.control_dt + 1.0)
        alloc = BaselineAllocator(st.ctl, st.task, st.home, AllocatorParams.from_scenario(scn, fl))
        for _ in range(cycles):
            m = st.measure()
            alloc.update(m, st.t, st.control_dt)
            vpp, vb = st.ctl.update(m)
            if not m.valid:
                vpp = np.where((st.ctl.phase == Controller.OFF)[:, None], 0.0, vpp)
            res = st.advance(vpp, vb)
            alloc.notify(res.visits)
            if not st.task.alive.any():
                break
        flowers += int(st.task.n_pollinated)
        minutes += cycles * scn.control_dt / 60.0
        c = st.task.counts()
        ended["burnt_out"] += c["burnt_out"]
        ended["crashed"] += c["crashes"]
    return flowers, minutes, ended


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", type=Path, default=SHIPPED,
                    help=f"stable-baselines3 PPO file (model.zip of examples/train_vec_ppo.py; default the shipped {SHIPPED.name})")
    ap.add_argument("--baselines-only", action="store_true", help="only random actions and the allocator")
    ap.add_argument("--scenario", default=None, help="scenario name or YAML path (default: the policy's, from its policy.json; else hover)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="scenario override on top of the policy's own (policy.json), repeatable")
    ap.add_argument("--seeds", type=int, default=10, help="evaluation episodes, seeds 10000, 10001, ... (default 10)")
    ap.add_argument("--duration", type=float, default=None, help="[s] simulated time per episode (default: the policy's training episode, else 30)")
    ap.add_argument("--fidelity", default="full", choices=["full", "averaged"], help="evaluation fidelity (default full)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON only")
    a = ap.parse_args(argv)
    meta = {}
    if not a.baselines_only:
        if not a.policy.is_file():
            ap.error(f"--policy: {a.policy} not found (a model.zip written by examples/train_vec_ppo.py)")
        side = a.policy.with_suffix(".json") if a.policy.name != "model.zip" else a.policy.parent / "policy.json"
        if side.is_file():
            try:
                meta = json.loads(side.read_text())
                meta["overrides"] = dict(meta.get("overrides", {}))
            except ValueError as e:
                ap.error(f"--policy: {side} is not valid JSON ({e})")
    a.scenario = a.scenario or meta.get("scenario", "hover")
    if a.seeds < 1 or (a.duration is not None and not a.duration > 0):
        ap.error("--seeds must be >= 1 and --duration > 0")
    try:
        ov = {**{k: v for k, v in meta.get("overrides", {}).items() if k != "simulation.fidelity"}, **_overrides(a.overrides)}
    except ValueError as e:
        ap.error(f"--set: {e}")
    from fwmav_swarm.envs.pollination import PollinationEnv
    probe = PollinationEnv(a.scenario, overrides=ov)
    cdt = probe.scenario.control_dt
    if a.duration is None:
        cycles = int(meta["max_cycles"]) if "max_cycles" in meta else int(round(30.0 / cdt))
    else:
        cycles = max(1, int(round(a.duration / cdt)))
    a.duration = cycles * cdt
    seeds = list(range(SEED0, SEED0 + a.seeds))
    t0 = time.perf_counter()
    rates, burnt, crashed = {}, {}, {}

    def keep(name, res):
        f, mnt, ended = res
        rates[name], burnt[name], crashed[name] = f / mnt, ended["burnt_out"], ended["crashed"]
    if not a.baselines_only:
        from stable_baselines3 import PPO
        try:
            model = PPO.load(a.policy, device="cpu")
        except (OSError, ValueError) as e:
            ap.error(f"--policy: cannot load {a.policy}: {e}")
        if model.observation_space.shape != probe.observation_space(probe.possible_agents[0]).shape:
            ap.error(f"--policy: {a.policy} takes observations of shape {model.observation_space.shape}, the scenario "
                     f"gives {probe.observation_space(probe.possible_agents[0]).shape}: use the scenario and --set flags it was trained with")
        keep("trained", run_env(a.scenario, ov, seeds, cycles, a.fidelity, lambda o: model.predict(o, deterministic=True)[0]))
    keep("random", run_env(a.scenario, ov, seeds, cycles, a.fidelity, None))
    keep("allocator", run_allocator(a.scenario, ov, seeds, cycles, a.fidelity, probe.calibration))
    out = {"policy": None if a.baselines_only else str(a.policy), "fidelity": a.fidelity, "scenario": str(a.scenario), "seeds": seeds,
           "flowers_per_min": rates, "burnt_out": burnt, "crashed": crashed, "vehicles": len(seeds) * probe.scenario.swarm.n_vehicles,
           "duration_s": a.duration, "overrides": ov, "wall_s": time.perf_counter() - t0}
    if a.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{a.scenario}, {a.fidelity} fidelity, {len(seeds)} seeds x {a.duration:g} s: flowers per minute "
          + ", ".join(f"{k} {v:.3g}" for k, v in rates.items()) + f" ({out['wall_s']:.0f} s wall)")
    print(f"vehicles burnt out / crashed of {out['vehicles']}: "
          + ", ".join(f"{k} {burnt[k]} / {crashed[k]}" for k in rates))
    return 0


if __name__ == "__main__":
    sys.exit(main())
