#!/usr/bin/env python3
"""Train one policy shared by every vehicle with Stable-Baselines3 PPO on the pollination environment.

Each vehicle is one sub-environment of a vector environment (SuperSuit `pettingzoo_env_to_vec_env_v1`,
`concat_vec_envs_v1` for several copies of the swarm), so PPO learns a single (parameter-shared)
policy from all of them. Vehicles that crash or burn out are replaced by zero observations until the
episode ends (`KeepAllAgents` below: SuperSuit's `black_death_v3` does the same but, in SuperSuit
3.11, ends the episode only when every agent is terminated AND truncated at once, which never happens
here), as the vector needs a fixed number of sub-environments.

    pip install torch==2.13.0 && pip install -e ".[train]"
    python examples/train_ppo.py --scenario hover --timesteps 20000 --out runs/ppo-hover
    python examples/train_ppo.py --scenario pollination --set swarm.n_vehicles=4 \\
        --set control.action_mode=waypoint --timesteps 100000

Writes into --out: model.zip (the SB3 model: PPO.load), training.json (settings, timesteps,
wall time, mean episode return per agent over the last episodes). Rewards are the scenario's task
terms (task.reward.*); for a plain hover the scenario's task.reward.alive (per second in the game)
is a useful term to raise: --set task.reward.alive=1.

Seeding: --seed seeds PyTorch, NumPy and the environments (simulation.seed of copy i = seed + i).
The PPO constructor is given no seed on purpose: SB3 2.x would call VecEnv.seed(), which SuperSuit
3.11's ConcatVecEnv lacks (AttributeError).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import sys
import time
from pathlib import Path

from fwmav_swarm.pollination.scenario import parse_override


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="train_ppo.py", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Example: python examples/train_ppo.py --scenario hover --timesteps 20000 --set task.reward.alive=1")
    p.add_argument("--scenario", default="hover", help="shipped scenario name or path to a scenario YAML file (default: hover)")
    p.add_argument("--timesteps", type=int, default=20000, help="agent-steps to train for (summed over all vehicles and copies; default 20000)")
    p.add_argument("--out", type=Path, default=None, help="output directory (default runs/ppo-<scenario>-<UTC timestamp>)")
    p.add_argument("--seed", type=int, default=0, help="seed of PyTorch, NumPy and the environments (default 0)")
    p.add_argument("--max-cycles", type=int, default=230, help="environment steps (wing beats) per episode (default 230 = 10 s)")
    p.add_argument("--n-envs", type=int, default=1, help="copies of the swarm in the vector environment (default 1)")
    p.add_argument("--n-steps", type=int, default=256, help="PPO rollout length per sub-environment (default 256)")
    p.add_argument("--batch-size", type=int, default=256, help="PPO minibatch size (default 256)")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="Adam learning rate (default 3e-4)")
    p.add_argument("--threads", type=int, default=1, help="engine threads per environment (default 1: the copies run in one process)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override (dotted key, YAML value), repeatable: --set control.action_mode=wrench")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    for name in ("timesteps", "max_cycles", "n_envs", "n_steps", "batch_size"):
        if getattr(a, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be a positive integer, got {getattr(a, name)}")
    if a.threads < 0:
        p.error(f"--threads must be >= 0 (0 = all cores), got {a.threads}")
    if not a.learning_rate > 0:
        p.error(f"--learning-rate must be positive, got {a.learning_rate}")
    if not 0 <= a.seed < 2**32:
        p.error(f"--seed must be in [0, 2^32), got {a.seed}")
    try:
        a.overrides = dict(parse_override(s) for s in a.overrides)
    except ValueError as e:
        p.error(f"--set {e}")
    return a


def keep_all_agents(par_env):
    """ParallelEnv wrapper with a fixed agent set for the episode: agents that left (crashed, burnt out)
    get zero observations and rewards until every agent is done (then all are done together)."""
    import numpy as np
    from pettingzoo.utils.wrappers import BaseParallelWrapper

    class KeepAllAgents(BaseParallelWrapper):
        def reset(self, seed=None, options=None):
            obs, infos = self.env.reset(seed=seed, options=options)
            self.agents = list(self.env.possible_agents)
            self._zero = np.zeros(self.observation_space(self.agents[0]).shape, np.float32)
            return {a: obs.get(a, self._zero) for a in self.agents}, {a: infos.get(a, {}) for a in self.agents}

        def step(self, actions):
            obs, rew, term, trunc, infos = self.env.step({a: actions[a] for a in self.env.agents})
            over = not self.env.agents
            out = ({a: obs.get(a, self._zero) if a in obs else self._zero for a in self.agents},
                   {a: float(rew.get(a, 0.0)) for a in self.agents},
                   {a: over and bool(term.get(a, True)) for a in self.agents},
                   {a: over and not bool(term.get(a, True)) for a in self.agents},
                   {a: infos.get(a, {}) for a in self.agents})
            if over:
                self.agents = []
            return out

    return KeepAllAgents(par_env)


def make_vec_env(args):
    """SB3 vector environment: every vehicle of every copy one sub-environment."""
    import supersuit as ss
    from stable_baselines3.common.vec_env import VecMonitor

    from fwmav_swarm.envs import pollination_v0

    ov = dict(args.overrides)
    ov.setdefault("simulation.threads", args.threads)
    ov.setdefault("simulation.seed", args.seed)
    env = pollination_v0.parallel_env(args.scenario, max_cycles=args.max_cycles, overrides=ov)
    n_agents = len(env.possible_agents)
    env = keep_all_agents(env)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, args.n_envs, num_cpus=0, base_class="stable_baselines3")
    return VecMonitor(vec), n_agents


class _Progress:
    """tqdm bar over agent-steps with the mean episode return (an SB3 callback)."""

    def __new__(cls, total: int, enabled: bool):
        from stable_baselines3.common.callbacks import BaseCallback

        class Bar(BaseCallback):
            def _on_training_start(self):
                from tqdm import tqdm
                self.bar = tqdm(total=total, unit="agent-step", unit_scale=True, desc="PPO", file=sys.stderr) if enabled else None

            def _on_step(self):
                if self.bar is not None:
                    buf = self.model.ep_info_buffer
                    if buf and self.n_calls % 50 == 0:
                        self.bar.set_postfix_str(f"episode return {sum(e['r'] for e in buf) / len(buf):.3g}", refresh=False)
                    self.bar.update(min(self.num_timesteps, total) - self.bar.n)   # redraws at most 10 times a second
                return True

            def _on_training_end(self):
                if self.bar is not None:
                    self.bar.close()

        return Bar()


def main(argv=None) -> int:
    args = parse_args(argv)
    from fwmav_swarm.pollination.scenario import ScenarioError

    try:
        import stable_baselines3  # noqa: F401
        import supersuit  # noqa: F401
        import torch
    except ImportError as e:
        print(f"error: {e.name} is missing; install the training extra: pip install torch==2.13.0 && "
              f"pip install -e '.[train]'", file=sys.stderr)
        return 2
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    set_random_seed(args.seed)
    torch.set_num_threads(1)
    try:
        vec, n_agents = make_vec_env(args)
    except (ScenarioError, ValueError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d-%H%M%S")
    out = args.out if args.out is not None else Path("runs") / f"ppo-{Path(str(args.scenario)).stem}-{stamp}"
    if out.exists() and not out.is_dir():
        print(f"error: --out {out} exists and is not a directory", file=sys.stderr)
        return 2
    n_sub = vec.num_envs
    n_steps = max(2, min(args.n_steps, args.timesteps // n_sub if args.timesteps >= 2 * n_sub else 2))
    batch = min(args.batch_size, n_steps * n_sub)
    model = PPO("MlpPolicy", vec, n_steps=n_steps, batch_size=batch, learning_rate=args.learning_rate,
                verbose=0, device="cpu")
    print(f"training PPO on {args.scenario}: {n_agents} vehicle(s) x {args.n_envs} cop(y/ies) = {n_sub} "
          f"sub-environments, {args.timesteps} agent-steps, rollout {n_steps} x {n_sub}", file=sys.stderr)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=_Progress(args.timesteps, not args.no_progress))
    wall = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f".model-{os.getpid()}.zip"
    model.save(tmp)
    os.replace(tmp, out / "model.zip")
    eps = list(model.ep_info_buffer)
    info = {"scenario": str(args.scenario), "overrides": args.overrides, "seed": args.seed, "n_vehicles": n_agents,
            "n_envs": args.n_envs, "max_cycles": args.max_cycles, "timesteps": int(model.num_timesteps),
            "wall_seconds": wall, "agent_steps_per_s": model.num_timesteps / wall if wall > 0 else None,
            "episodes": len(eps), "mean_episode_return": float(sum(e["r"] for e in eps) / len(eps)) if eps else None,
            "observation_size": int(vec.observation_space.shape[0]), "action_size": int(vec.action_space.shape[0]),
            "model": str(out / "model.zip")}
    tmp = out / f".training-{os.getpid()}.json"
    tmp.write_text(json.dumps(info, indent=2) + "\n")
    os.replace(tmp, out / "training.json")
    vec.close()
    ret = "n/a" if info["mean_episode_return"] is None else f"{info['mean_episode_return']:.4g}"
    print(f"trained {info['timesteps']} agent-steps in {wall:.1f} s ({info['agent_steps_per_s']:.0f} agent-steps/s), "
          f"{len(eps)} episodes, mean episode return {ret}\nmodel: {out / 'model.zip'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
