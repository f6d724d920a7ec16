#!/usr/bin/env python3
"""Train one policy shared by every vehicle with Stable-Baselines3 PPO on the vectorised pollination
environment (fwmav_swarm.envs.vector), by default at averaged fidelity, and evaluate it at full fidelity.

Every agent of every copy is one sub-environment of `AgentVecEnv` (no SuperSuit); the E copies'
vehicles advance in one engine call per step. The learning curve (mean return of the agent-episodes
that ended in each rollout, and flowers pollinated per simulated minute per copy, against
agent-steps) is written to training.json and plotted to learning_curve.png; after training, the
policy (deterministic) and uniform random actions are evaluated on `--eval-seeds` seeds not used in
training (training seeds are seed .. seed + num_envs - 1 and their successors drawn by the copies'
own generators; evaluation seeds start at 10_000) at `--eval-fidelity` (default full).

    nice -n 10 python examples/train_vec_ppo.py --scenario hover --num-envs 8 --timesteps 50000 \\
        --set control.action_mode=wrench --set task.reward.alive=1 --out runs/vec-ppo-hover

Writes into --out: model.zip (stable_baselines3.PPO.load), training.json, learning_curve.png.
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

from fwmav_swarm.pollination.scenario import parse_override

EVAL_SEED0 = 10_000


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="train_vec_ppo.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="hover", help="shipped scenario name or scenario YAML path (default hover)")
    p.add_argument("--timesteps", type=int, default=50000, help="agent-steps to train for (default 50000)")
    p.add_argument("--num-envs", type=int, default=8, help="copies E of the scenario in the one engine (default 8)")
    p.add_argument("--fidelity", default="averaged", choices=["full", "averaged"], help="training fidelity (default averaged)")
    p.add_argument("--eval-fidelity", default="full", choices=["full", "averaged"], help="evaluation fidelity (default full)")
    p.add_argument("--eval-seeds", type=int, default=3, help="evaluation episodes (seeds 10000, 10001, ...; 0 = none; default 3)")
    p.add_argument("--max-cycles", type=int, default=230, help="environment steps per episode (default 230 = 10 s)")
    p.add_argument("--n-steps", type=int, default=128, help="PPO rollout length per sub-environment (default 128)")
    p.add_argument("--batch-size", type=int, default=256, help="PPO minibatch size (default 256)")
    p.add_argument("--n-epochs", type=int, default=5, help="PPO epochs per rollout (default 5)")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="Adam learning rate (default 3e-4)")
    p.add_argument("--seed", type=int, default=0, help="seed of PyTorch, NumPy and the copies (default 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override (dotted key, YAML value), repeatable")
    p.add_argument("--out", type=Path, default=None, help="output directory (default runs/vec-ppo-<scenario>-<UTC time>)")
    p.add_argument("--no-plot", action="store_true", help="no learning_curve.png")
    a = p.parse_args(argv)
    for name in ("timesteps", "num_envs", "max_cycles", "n_steps", "batch_size", "n_epochs"):
        if getattr(a, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be a positive integer, got {getattr(a, name)}")
    if a.eval_seeds < 0:
        p.error(f"--eval-seeds must be >= 0, got {a.eval_seeds}")
    if not a.learning_rate > 0:
        p.error(f"--learning-rate must be > 0, got {a.learning_rate}")
    try:
        a.override_dict = dict(parse_override(s) for s in a.overrides)
    except ValueError as e:
        p.error(f"--set: {e}")
    return a


def evaluate(policy, scenario, overrides: dict, calibration, seeds, max_cycles: int, fidelity: str) -> dict:
    """Mean return per agent-episode and flowers pollinated per minute over one episode per seed;
    policy(obs (N, obs_size)) -> actions (N, d), or None for uniform random actions."""
    from fwmav_swarm.envs.vector import VecPollinationEnv
    venv = VecPollinationEnv(scenario, num_envs=len(seeds), max_cycles=max_cycles, calibration=calibration,
                             overrides={**overrides, "simulation.fidelity": fidelity})
    obs, _ = venv.reset(seed=list(seeds))
    rng = np.random.default_rng(12345)
    E, N, d = venv.num_envs, venv.n_agents, venv.action_dim
    ret = np.zeros((E, N))
    done = np.zeros(E, bool)
    flowers = np.zeros(E)
    minutes = np.zeros(E)
    while not done.all():
        if policy is None:
            A = rng.uniform(-1, 1, (E, N, d))
        else:
            A = policy(obs.reshape(E * N, -1)).reshape(E, N, d)
        cycles = np.array([c.num_cycles for c in venv.copies])
        obs, rew, term, trunc, info = venv.step(A)
        ret += np.where(done[:, None], 0.0, rew)
        flowers += np.where(done, 0, info["pollinated"])
        for e in range(E):
            if not done[e] and info["reset"][e]:
                done[e] = True
                minutes[e] = (cycles[e] + 1) * venv.scenario.control_dt / 60.0
    venv.close()
    return {"seeds": [int(s) for s in seeds], "fidelity": fidelity, "mean_return": float(ret.mean()),
            "return_per_seed": [float(x) for x in ret.mean(1)],
            "flowers_per_min": float(np.sum(flowers) / max(np.sum(minutes), 1e-12))}


def main(argv=None) -> int:
    a = parse_args(argv)
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.utils import set_random_seed

    from fwmav_swarm.envs.vector import AgentVecEnv, VecPollinationEnv
    from fwmav_swarm.files import atomic_path

    torch.set_num_threads(1)
    set_random_seed(a.seed)
    out = a.out or Path("runs") / f"vec-ppo-{Path(str(a.scenario)).stem}-{_dt.datetime.now(_dt.timezone.utc):%Y%m%d-%H%M%S}"
    ov = {**a.override_dict, "simulation.fidelity": a.fidelity}
    venv = VecPollinationEnv(a.scenario, num_envs=a.num_envs, max_cycles=a.max_cycles, overrides=ov)
    env = AgentVecEnv(venv, seed=a.seed)
    curve: list[dict] = []

    class Curve(BaseCallback):
        """Mean return of the agent-episodes that ended in each rollout (dead padding excluded) and
        flowers pollinated per simulated minute of each copy."""

        def __init__(self):
            super().__init__()
            self.acc = np.zeros(env.num_envs)
            self.done_returns: list[float] = []
            self.t0 = time.perf_counter()

        def _on_rollout_start(self):
            self.pol = 0
            self.k0 = self.num_timesteps

        def _on_step(self) -> bool:
            r, d, infos = self.locals["rewards"], self.locals["dones"], self.locals["infos"]
            self.acc += r
            self.pol += int(venv.last_infos["pollinated"].sum())
            for k in np.flatnonzero(d):
                if not infos[k].get("padding"):
                    self.done_returns.append(float(self.acc[k]))
                self.acc[k] = 0.0
            return True

        def _on_rollout_end(self):
            steps = (self.num_timesteps - self.k0) / env.num_envs          # env steps of every copy
            minutes = steps * venv.scenario.control_dt / 60.0 * venv.num_envs
            pol = self.pol
            curve.append({"agent_steps": int(self.num_timesteps), "wall_s": time.perf_counter() - self.t0,
                          "episodes": len(self.done_returns),
                          "mean_return": float(np.mean(self.done_returns)) if self.done_returns else None,
                          "flowers_per_min": float(max(pol, 0) / minutes) if minutes > 0 else None})
            c = curve[-1]
            print(f"agent-steps {c['agent_steps']}, {c['wall_s']:.0f} s: {c['episodes']} agent-episodes, mean return "
                  f"{c['mean_return'] if c['mean_return'] is None else round(c['mean_return'], 3)}, flowers/min "
                  f"{c['flowers_per_min']:.3g}", file=sys.stderr, flush=True)
            self.done_returns = []

    model = PPO("MlpPolicy", env, n_steps=a.n_steps, batch_size=a.batch_size, n_epochs=a.n_epochs,
                learning_rate=a.learning_rate, seed=a.seed, verbose=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=a.timesteps, callback=Curve())
    wall = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "model.zip") as tmp:
        model.save(str(tmp))
        if Path(str(tmp) + ".zip").exists():
            os.replace(str(tmp) + ".zip", tmp)
    info = {"scenario": str(a.scenario), "overrides": a.override_dict, "fidelity": a.fidelity, "num_envs": a.num_envs,
            "n_agents": venv.n_agents, "timesteps": int(model.num_timesteps), "wall_s": wall,
            "agent_steps_per_s": model.num_timesteps / wall, "max_cycles": a.max_cycles, "seed": a.seed,
            "curve": curve}
    if a.eval_seeds:
        seeds = list(range(EVAL_SEED0, EVAL_SEED0 + a.eval_seeds))

        def pol(o):
            return model.predict(o, deterministic=True)[0]
        ev = {"trained": evaluate(pol, a.scenario, a.override_dict, venv.copies[0].calibration, seeds, a.max_cycles, a.eval_fidelity),
              "random": evaluate(None, a.scenario, a.override_dict, venv.copies[0].calibration, seeds, a.max_cycles, a.eval_fidelity)}
        if a.eval_fidelity != a.fidelity:   # the fidelity gap: the same policy at the training fidelity
            ev["trained_at_training_fidelity"] = evaluate(pol, a.scenario, a.override_dict, venv.copies[0].calibration,
                                                          seeds, a.max_cycles, a.fidelity)
        info["evaluation"] = ev
    with atomic_path(out / "training.json") as tmp:
        Path(tmp).write_text(json.dumps(info, indent=1))
    if not a.no_plot and curve:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        x = [c["agent_steps"] for c in curve]
        ax[0].plot(x, [c["mean_return"] if c["mean_return"] is not None else np.nan for c in curve], "o-")
        ax[0].set_xlabel("agent-steps"); ax[0].set_ylabel("mean return per agent-episode")
        ax[1].plot(x, [c["flowers_per_min"] for c in curve], "o-")
        ax[1].set_xlabel("agent-steps"); ax[1].set_ylabel("flowers pollinated / min / copy")
        fig.suptitle(f"PPO, {a.scenario}, {a.fidelity} fidelity, {a.num_envs} copies x {venv.n_agents} agents")
        fig.tight_layout()
        with atomic_path(out / "learning_curve.png") as tmp:
            fig.savefig(tmp, format="png", dpi=90)
        plt.close(fig)
    print(json.dumps({k: v for k, v in info.items() if k != "curve"}, indent=1))
    print(f"output: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
