#!/usr/bin/env python3
"""Train one policy shared by every vehicle with RLlib PPO on the pollination environment, on Ray.

The environment is `fwmav_swarm.envs.pollination_v0.parallel_env` (PettingZoo ParallelEnv) seen by
RLlib through its PettingZoo wrapper (`ray.rllib.env.wrappers.pettingzoo_env.ParallelPettingZooEnv`),
or with `--num-envs E` the vectorised environment: E copies of the scenario in one engine call per
step (`fwmav_swarm.envs.rllib_vector.RLlibVecMultiAgentEnv`, agents "c<e>_vehicle_<i>").
Every agent maps to the one policy "shared" (parameter sharing: all vehicles' experience trains it).
`--num-env-runners N` environment runners (Ray actors, one CPU each) collect the experience in
parallel, each with its own copy of the swarm; 0 collects in the driver process. Without
`--address` a local Ray instance is started on this machine's cores; with it the training joins
that cluster (every node needs fwmav-swarm installed).

    pip install torch==2.13.0 && pip install -e ".[rllib]"     # torch first: the CPU build
    python examples/train_rllib.py --scenario hover --iterations 20 --num-env-runners 2 \\
        --set task.reward.alive=1 --out runs/rllib-hover
    python examples/train_rllib.py --scenario pollination --set swarm.n_vehicles=4 --num-env-runners 2
    python examples/train_rllib.py --scenario pollination --set swarm.n_vehicles=4 --num-envs 16 \
        --set simulation.fidelity=averaged --num-env-runners 1      # 16 swarms per runner, one engine

Writes into --out: checkpoint/ (Algorithm.save_to_path; restore with
ray.rllib.algorithms.algorithm.Algorithm.from_checkpoint) and training.json (settings and, per
iteration, env steps sampled, mean episode return summed over agents, wall time). Rewards are the
scenario's task terms (task.reward.*); for a plain hover task.reward.alive is a useful term to raise.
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

ENV_NAME = "fwmav_pollination_v0"
POLICY = "shared"


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="train_rllib.py", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Example: python examples/train_rllib.py --scenario hover --iterations 20 --num-env-runners 2")
    p.add_argument("--scenario", default="hover", help="shipped scenario name or path to a scenario YAML file (default: hover)")
    p.add_argument("--num-env-runners", type=int, default=2,
                   help="RLlib environment runners collecting experience in parallel (Ray actors, one CPU each; "
                        "0 = in the driver; default 2)")
    p.add_argument("--num-envs", type=int, default=0,
                   help="copies of the scenario per env runner, stepped in one engine call "
                        "(envs.rllib_vector; 0 = one PettingZoo env per runner; default 0)")
    p.add_argument("--iterations", type=int, default=10, help="training iterations (default 10)")
    p.add_argument("--train-batch-size", type=int, default=1000,
                   help="env steps per training iteration, summed over the runners (default 1000); with "
                        "--num-envs E one env step is E x N agent-steps")
    p.add_argument("--minibatch-size", type=int, default=128, help="PPO minibatch size (default 128)")
    p.add_argument("--num-epochs", type=int, default=5, help="PPO epochs over each batch (default 5)")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="Adam learning rate (default 3e-4)")
    p.add_argument("--hidden", default="64,64", help="hidden layer sizes of the policy and value networks (default 64,64)")
    p.add_argument("--max-cycles", type=int, default=230, help="environment steps (wing beats) per episode (default 230 = 10 s)")
    p.add_argument("--seed", type=int, default=0, help="seed of RLlib and the environments (default 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override (dotted key, YAML value), repeatable: --set swarm.n_vehicles=2")
    p.add_argument("--address", metavar="ADDR", help="join this Ray cluster (default: start a local Ray instance)")
    p.add_argument("--out", type=Path, default=None, help="output directory (default runs/rllib-<scenario>-<UTC timestamp>)")
    a = p.parse_args(argv)
    for name in ("iterations", "train_batch_size", "minibatch_size", "num_epochs", "max_cycles"):
        if getattr(a, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be a positive integer, got {getattr(a, name)}")
    if a.num_env_runners < 0:
        p.error(f"--num-env-runners must be >= 0, got {a.num_env_runners}")
    if a.num_envs < 0:
        p.error(f"--num-envs must be >= 0 (0: the PettingZoo env), got {a.num_envs}")
    if a.minibatch_size > a.train_batch_size:
        p.error(f"--minibatch-size ({a.minibatch_size}) must not exceed --train-batch-size ({a.train_batch_size})")
    if not a.learning_rate > 0:
        p.error(f"--learning-rate must be positive, got {a.learning_rate}")
    if not 0 <= a.seed < 2**32:
        p.error(f"--seed must be in [0, 2^32), got {a.seed}")
    try:
        a.hidden = [int(x) for x in a.hidden.split(",")]
        assert a.hidden and all(h > 0 for h in a.hidden)
    except (ValueError, AssertionError):
        p.error(f"--hidden expects comma-separated positive layer sizes such as 64,64, got {a.hidden!r}")
    try:
        a.overrides = dict(parse_override(s) for s in a.overrides)
    except ValueError as e:
        p.error(f"--set {e}")
    return a


def make_env(env_config: dict):
    """RLlib env creator (runs in every env runner): the ParallelEnv in RLlib's PettingZoo wrapper, or
    with num_envs > 0 that many copies in one engine (RLlibVecMultiAgentEnv)."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from fwmav_swarm.envs import pollination_v0

    ov = dict(env_config.get("overrides") or {})
    ov.setdefault("simulation.threads", 1)   # one engine thread per runner: runners are the parallelism
    worker = getattr(env_config, "worker_index", 0)
    ov.setdefault("simulation.seed", int(env_config.get("seed", 0)) + int(worker))
    E = int(env_config.get("num_envs", 0))
    if E > 0:
        from fwmav_swarm.envs.rllib_vector import RLlibVecMultiAgentEnv
        # copy e of runner w starts with episode seed (seed + w) E + e: no two copies of two runners share one
        return RLlibVecMultiAgentEnv({"scenario": env_config["scenario"], "num_envs": E,
                                      "max_cycles": env_config["max_cycles"], "overrides": ov,
                                      "seed": ov["simulation.seed"] * E})
    return ParallelPettingZooEnv(pollination_v0.parallel_env(scenario=env_config["scenario"],
                                                              max_cycles=env_config["max_cycles"], overrides=ov))


def build_config(a: argparse.Namespace):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    register_env(ENV_NAME, make_env)
    return (
        PPOConfig()
        .environment(ENV_NAME, env_config={"scenario": a.scenario, "max_cycles": a.max_cycles,
                                           "overrides": a.overrides, "seed": a.seed, "num_envs": a.num_envs})
        .framework("torch")
        # sample_timeout_s: RLlib's default (60 s) drops a runner's samples when collecting them takes
        # longer, which a batch of E copies' env steps can (one env step = E x N agent-steps)
        .env_runners(num_env_runners=a.num_env_runners, num_envs_per_env_runner=1, num_cpus_per_env_runner=1,
                     sample_timeout_s=3600.0)
        .multi_agent(policies={POLICY}, policy_mapping_fn=lambda agent_id, *args, **kwargs: POLICY)
        .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs={POLICY: RLModuleSpec(
            model_config=DefaultModelConfig(fcnet_hiddens=a.hidden, vf_share_layers=False))}))
        .training(train_batch_size_per_learner=a.train_batch_size, minibatch_size=a.minibatch_size,
                  num_epochs=a.num_epochs, lr=a.learning_rate)
        .debugging(seed=a.seed)
    )


def _get(d: dict, *path, default=None):
    for k in path:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def _count(x):
    """A step or episode count as an integer (RLlib's metrics report them as floats, e.g. 800.0);
    dicts (per agent, per policy) count by key; anything else (None) unchanged."""
    if isinstance(x, dict):
        return {k: _count(v) for k, v in x.items()}
    if isinstance(x, (int, float)) and not isinstance(x, bool) and float(x).is_integer():
        return int(x)
    return x


def validate_scenario(a: argparse.Namespace) -> str | None:
    """The scenario and overrides as the environment will load them; an error message or None."""
    from fwmav_swarm.pollination.scenario import ScenarioError, load_scenario
    try:
        load_scenario(a.scenario, a.overrides)
    except ScenarioError as e:
        return str(e)
    return None


def main(argv=None) -> int:
    a = parse_args(argv)
    err = validate_scenario(a)
    if err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        import ray
        import torch  # noqa: F401
        from ray.rllib.algorithms.ppo import PPOConfig  # noqa: F401
    except ImportError as e:
        print(f"error: {e}. This example needs RLlib and PyTorch: pip install torch==2.13.0 && "
              f"pip install '.[rllib]'", file=sys.stderr)
        return 1
    out = a.out or Path("runs") / f"rllib-{Path(a.scenario).stem}-{_dt.datetime.now(_dt.timezone.utc):%Y%m%d-%H%M%S}"
    if out.exists() and not out.is_dir():
        print(f"error: --out {out}: exists and is not a directory", file=sys.stderr)
        return 2
    started = False
    if ray.is_initialized() and a.address:
        print("error: --address: Ray is already initialised in this process", file=sys.stderr)
        return 2
    if not ray.is_initialized():
        kw = dict(include_dashboard=False, log_to_driver=False, logging_level="warning")
        ray.init(address=a.address, **kw) if a.address else ray.init(address="local", num_cpus=os.cpu_count(), **kw)
        started = True
    t0 = time.perf_counter()
    history = []
    try:
        algo = build_config(a).build_algo()
        copies = f", {a.num_envs} copies per runner in one engine" if a.num_envs else ""
        print(f"PPO, one shared policy for every vehicle of {a.scenario!r}, {a.num_env_runners} env runner(s){copies}, "
              f"{a.train_batch_size} env steps per iteration", flush=True)
        for i in range(1, a.iterations + 1):
            r = algo.train()
            row = {"iteration": i,
                   "env_steps_sampled": _count(_get(r, "env_runners", "num_env_steps_sampled_lifetime")),
                   "agent_steps_sampled": _count(_get(r, "env_runners", "num_agent_steps_sampled_lifetime")),   # per agent
                   "policy_steps_sampled": _count(_get(r, "env_runners", "num_module_steps_sampled_lifetime")),  # per policy
                   "policies_trained": sorted(k for k in (r.get("learners") or {}) if not k.startswith("__")),
                   "episode_return_mean": _get(r, "env_runners", "episode_return_mean"),
                   "episodes": _count(_get(r, "env_runners", "num_episodes_lifetime")),
                   "wall_seconds": time.perf_counter() - t0}
            history.append(row)
            ret = row["episode_return_mean"]
            print(f"iteration {i}/{a.iterations}: {row['env_steps_sampled']} env steps, mean episode return "
                  f"{'n/a (no episode finished yet)' if ret is None else f'{ret:.3f}'}, {row['wall_seconds']:.1f} s",
                  flush=True)
        out.mkdir(parents=True, exist_ok=True)
        ckpt = algo.save_to_path(str((out / "checkpoint").resolve()))
        algo.stop()
    finally:
        if started:
            ray.shutdown()
    info = {"scenario": a.scenario, "overrides": a.overrides, "num_env_runners": a.num_env_runners, "num_envs": a.num_envs,
            "iterations": a.iterations, "train_batch_size": a.train_batch_size, "minibatch_size": a.minibatch_size,
            "num_epochs": a.num_epochs, "learning_rate": a.learning_rate, "hidden": a.hidden,
            "max_cycles": a.max_cycles, "seed": a.seed, "policy": POLICY, "checkpoint": str(ckpt),
            "history": history}
    tmp = out / ".training.json.tmp"
    tmp.write_text(json.dumps(info, indent=2, default=str) + "\n")
    os.replace(tmp, out / "training.json")
    print(f"checkpoint: {ckpt}\ntraining.json: {out / 'training.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
