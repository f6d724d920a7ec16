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

Writes into --out: model.zip (stable_baselines3.PPO.load), policy.json (the scenario and overrides
the policy was trained with: benchmarks/eval_policy.py reads it), training.json, learning_curve.png,
and best/ (model.zip, policy.json): the policy when the mean flowers pollinated per minute over the
last 25 rollouts was highest (the final policy need not be the best one; training can sag).

Interrupted runs resume: every --checkpoint-every agent-steps (and on Ctrl-C or SIGTERM) the model,
its optimiser and the learning curve so far are saved to --out/checkpoint/; `--resume DIR` continues
that run with its own settings up to --timesteps (the copies restart their episodes from fresh
seeds, so a resumed run is not bitwise the uninterrupted one).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from fwmav_swarm.pollination.scenario import parse_override

EVAL_SEED0 = 10_000
BEST_WINDOW = 25   # rollouts: OUT/best/ keeps the policy with the best mean flowers/min over this many


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="train_vec_ppo.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="hover", help="shipped scenario name or scenario YAML path (default hover)")
    p.add_argument("--timesteps", type=int, default=50000, help="agent-steps to train for (default 50000)")
    p.add_argument("--num-envs", type=int, default=8, help="copies E of the scenario in the one engine (default 8)")
    p.add_argument("--workers", type=int, default=1,
                   help="processes the copies are spread over (fwmav_swarm.envs.sharded; the same numbers as 1; "
                        "default 1: all in this process)")
    p.add_argument("--fidelity", default="averaged", choices=["full", "averaged"], help="training fidelity (default averaged)")
    p.add_argument("--eval-fidelity", default="full", choices=["full", "averaged"], help="evaluation fidelity (default full)")
    p.add_argument("--eval-seeds", type=int, default=3, help="evaluation episodes (seeds 10000, 10001, ...; 0 = none; default 3)")
    p.add_argument("--max-cycles", type=int, default=230, help="environment steps per episode (default 230 = 10 s)")
    p.add_argument("--n-steps", type=int, default=128, help="PPO rollout length per sub-environment (default 128)")
    p.add_argument("--batch-size", type=int, default=256, help="PPO minibatch size (default 256)")
    p.add_argument("--n-epochs", type=int, default=5, help="PPO epochs per rollout (default 5)")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="Adam learning rate (default 3e-4)")
    p.add_argument("--lr-schedule", default="constant", choices=["constant", "linear"],
                   help="constant, or linear decay from --learning-rate to 0 over --timesteps (default constant)")
    p.add_argument("--gamma", type=float, default=0.99, help="discount per environment step (default 0.99: a 100-step, 4.3 s horizon at 23 Hz)")
    p.add_argument("--gae-lambda", type=float, default=0.95, help="GAE lambda (default 0.95)")
    p.add_argument("--ent-coef", type=float, default=0.0, help="entropy bonus (default 0)")
    p.add_argument("--log-std-init", type=float, default=0.0, help="initial log standard deviation of the Gaussian actions (default 0: sigma 1 on [-1, 1])")
    p.add_argument("--net-arch", default="64,64", help="hidden layer sizes of the policy and value MLPs, comma-separated (default 64,64)")
    p.add_argument("--seed", type=int, default=0, help="seed of PyTorch, NumPy and the copies (default 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="scenario override (dotted key, YAML value), repeatable")
    p.add_argument("--out", type=Path, default=None, help="output directory (default runs/vec-ppo-<scenario>-<UTC time>)")
    p.add_argument("--checkpoint-every", type=int, default=100_000, metavar="AGENT_STEPS",
                   help="save a resumable checkpoint to OUT/checkpoint/ this often (default 100000; 0 = only on interrupt and at the end)")
    p.add_argument("--resume", type=Path, default=None, metavar="DIR",
                   help="continue the run in DIR (its checkpoint/ and settings) up to --timesteps agent-steps in all")
    p.add_argument("--init-policy", type=Path, default=None, metavar="MODEL_ZIP",
                   help="start from this policy's weights (a model.zip of train_vec_ppo.py, e.g. "
                        "examples/policies/pollination4_velocity_ppo.zip): fine-tuning, with the PPO settings of "
                        "this command line; its log standard deviation replaces --log-std-init. Its observation and "
                        "action spaces must be this scenario's")
    p.add_argument("--no-plot", action="store_true", help="no learning_curve.png")
    a = p.parse_args(argv)
    if a.checkpoint_every < 0:
        p.error(f"--checkpoint-every must be >= 0, got {a.checkpoint_every}")
    if a.resume is not None:
        state = a.resume / "checkpoint" / "state.json"
        if not state.is_file():
            p.error(f"--resume: {state} not found (expected a directory written by train_vec_ppo.py with a checkpoint/ in it)")
        try:
            saved = json.loads(state.read_text())["args"]
        except (ValueError, KeyError) as e:
            p.error(f"--resume: {state} is not a train_vec_ppo checkpoint state ({e})")
        timesteps = a.timesteps if "--timesteps" in (argv if argv is not None else sys.argv[1:]) else saved["timesteps"]
        given = argv if argv is not None else sys.argv[1:]
        workers = a.workers if "--workers" in given else saved.get("workers", 1)    # a speed setting: may change
        a = argparse.Namespace(**{**vars(p.parse_args([])), **saved, "resume": a.resume, "out": a.resume, "timesteps": timesteps,
                                  "no_plot": a.no_plot, "workers": workers})
    if a.init_policy is not None and a.resume is None and not a.init_policy.is_file():
        p.error(f"--init-policy: {a.init_policy} not found (expected a model.zip written by train_vec_ppo.py)")
    for name in ("timesteps", "num_envs", "workers", "max_cycles", "n_steps", "batch_size", "n_epochs"):
        if getattr(a, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be a positive integer, got {getattr(a, name)}")
    if a.eval_seeds < 0:
        p.error(f"--eval-seeds must be >= 0, got {a.eval_seeds}")
    if not a.learning_rate > 0:
        p.error(f"--learning-rate must be > 0, got {a.learning_rate}")
    for name in ("gamma", "gae_lambda"):
        if not 0.0 < getattr(a, name) <= 1.0:
            p.error(f"--{name.replace('_', '-')} must be in (0, 1], got {getattr(a, name)}")
    if not a.ent_coef >= 0:
        p.error(f"--ent-coef must be >= 0, got {a.ent_coef}")
    try:
        a.net_arch_list = [int(x) for x in a.net_arch.split(",")]
        if not a.net_arch_list or min(a.net_arch_list) < 1:
            raise ValueError
    except ValueError:
        p.error(f"--net-arch: expected positive integers separated by commas (e.g. 64,64), got {a.net_arch!r}")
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


def plot_curve(curve: list[dict], title: str, path: Path, window: int = BEST_WINDOW) -> None:
    """learning_curve.png: mean return per agent-episode, flowers pollinated per simulated minute
    per copy, and reward per agent-step against agent-steps, each rollout a faint point with the
    running mean over `window` rollouts drawn over it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fwmav_swarm.files import atomic_path
    x = np.array([c["agent_steps"] for c in curve], float)
    cols = [("mean_return", "mean return per agent-episode"), ("flowers_per_min", "flowers pollinated / min / copy"),
            ("reward_per_agent_step", "reward per agent-step")]
    cols = [(k, lab) for k, lab in cols if any(c.get(k) is not None for c in curve)]
    fig, axs = plt.subplots(1, len(cols), figsize=(4.6 * len(cols), 3.6))
    for ax, (k, lab) in zip(np.atleast_1d(axs), cols):
        y = np.array([c.get(k) if c.get(k) is not None else np.nan for c in curve], float)
        ax.plot(x, y, ".", color="C0", alpha=0.25, ms=3, label="per rollout")
        if len(y) >= window:
            ok = np.isfinite(y)
            ker = np.ones(window)
            num = np.convolve(np.where(ok, y, 0.0), ker, "valid")
            den = np.convolve(ok.astype(float), ker, "valid")
            ax.plot(x[window - 1:], num / np.maximum(den, 1), "-", color="C1", lw=2, label=f"mean of {window} rollouts")
        ax.set_xlabel("agent-steps")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    np.atleast_1d(axs)[0].legend(loc="lower right", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)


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
    ckpt = out / "checkpoint"
    resumed = a.resume is not None
    done_before = 0
    curve: list[dict] = []
    wall_before = 0.0
    if resumed:
        st = json.loads((ckpt / "state.json").read_text())
        curve, done_before, wall_before = st["curve"], int(st["timesteps_done"]), float(st["wall_s"])
        if done_before >= a.timesteps:
            print(f"--resume: {out} has {done_before} agent-steps already (>= --timesteps {a.timesteps}); "
                  f"pass a larger --timesteps to train on", file=sys.stderr)
            return 2
        # fresh episode seeds for the resumed copies (the saved copies' generators are not restored)
        a_seed = a.seed + done_before
    else:
        a_seed = a.seed
    if a.workers > a.num_envs:
        print(f"--workers {a.workers}: at most --num-envs ({a.num_envs}) processes", file=sys.stderr)
        return 2
    if a.workers == 1:
        venv = VecPollinationEnv(a.scenario, num_envs=a.num_envs, max_cycles=a.max_cycles, overrides=ov)
    else:
        from fwmav_swarm.envs.sharded import ShardedVecPollinationEnv
        venv = ShardedVecPollinationEnv(a.scenario, num_envs=a.num_envs, workers=a.workers, max_cycles=a.max_cycles,
                                        overrides=ov)
    env = AgentVecEnv(venv, seed=a_seed)
    saved_args = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(a).items()
                  if k not in ("override_dict", "net_arch_list", "resume")}

    def save_policy(model, folder: Path) -> None:
        """model.zip and, beside it, policy.json: the scenario and overrides benchmarks/eval_policy.py
        needs to evaluate it."""
        with atomic_path(folder / "model.zip") as tmp:
            model.save(str(tmp))
            if Path(str(tmp) + ".zip").exists():
                os.replace(str(tmp) + ".zip", tmp)
        with atomic_path(folder / "policy.json") as tmp:
            Path(tmp).write_text(json.dumps({"scenario": str(a.scenario), "overrides": a.override_dict,
                                             "max_cycles": a.max_cycles, "trained_fidelity": a.fidelity,
                                             "agent_steps": int(model.num_timesteps)}, indent=1))

    def save_checkpoint(model, wall_s: float) -> None:
        """The model with its optimiser, and the state to continue from, each written atomically
        (a kill during a save leaves the previous checkpoint whole)."""
        save_policy(model, ckpt)
        with atomic_path(ckpt / "state.json") as tmp:
            Path(tmp).write_text(json.dumps({"args": saved_args, "timesteps_done": int(model.num_timesteps),
                                             "wall_s": wall_s, "curve": curve}, indent=1))

    class Curve(BaseCallback):
        """Mean return of the agent-episodes that ended in each rollout (dead padding excluded) and
        flowers pollinated per simulated minute of each copy; checkpoints every --checkpoint-every."""

        def __init__(self):
            super().__init__()
            self.acc = np.zeros(env.num_envs)
            self.done_returns: list[float] = []
            self.t0 = time.perf_counter()
            self.next_ckpt = None
            self.best = -np.inf

        def _on_rollout_start(self):
            self.pol = 0
            self.rsum = 0.0
            self.k0 = self.num_timesteps
            if self.next_ckpt is None:
                every = a.checkpoint_every
                self.next_ckpt = (self.num_timesteps // every + 1) * every if every else None

        def _on_step(self) -> bool:
            r, d, infos = self.locals["rewards"], self.locals["dones"], self.locals["infos"]
            self.acc += r
            self.rsum += float(np.sum(r))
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
            curve.append({"agent_steps": int(self.num_timesteps), "wall_s": wall_before + time.perf_counter() - self.t0,
                          "episodes": len(self.done_returns),
                          "mean_return": float(np.mean(self.done_returns)) if self.done_returns else None,
                          "reward_per_agent_step": self.rsum / max(self.num_timesteps - self.k0, 1),
                          "flowers_per_min": float(max(pol, 0) / minutes) if minutes > 0 else None})
            c = curve[-1]
            print(f"agent-steps {c['agent_steps']}, {c['wall_s']:.0f} s: {c['episodes']} agent-episodes, mean return "
                  f"{c['mean_return'] if c['mean_return'] is None else round(c['mean_return'], 3)}, flowers/min "
                  f"{c['flowers_per_min']:.3g}, reward per agent-step {c['reward_per_agent_step']:.4g}", file=sys.stderr, flush=True)
            self.done_returns = []
            # the best policy so far by flowers/min over the last BEST_WINDOW rollouts (training can sag)
            recent = [x["flowers_per_min"] for x in curve[-BEST_WINDOW:] if x["flowers_per_min"] is not None]
            if len(recent) == BEST_WINDOW and np.mean(recent) > self.best and np.mean(recent) > 0:
                self.best = float(np.mean(recent))
                save_policy(self.model, out / "best")
            if self.next_ckpt is not None and self.num_timesteps >= self.next_ckpt:
                save_checkpoint(self.model, c["wall_s"])
                self.next_ckpt += a.checkpoint_every

    if resumed:
        model = PPO.load(str(ckpt / "model.zip"), env=env, device="cpu")
        print(f"resuming {out} at {done_before} agent-steps", file=sys.stderr, flush=True)
    else:
        model = PPO("MlpPolicy", env, n_steps=a.n_steps, batch_size=a.batch_size, n_epochs=a.n_epochs,
                    learning_rate=(a.learning_rate if a.lr_schedule == "constant"
                                   else (lambda remaining, lr0=a.learning_rate: lr0 * remaining)),
                    gamma=a.gamma, gae_lambda=a.gae_lambda, ent_coef=a.ent_coef,
                    policy_kwargs={"log_std_init": a.log_std_init, "net_arch": a.net_arch_list},
                    seed=a.seed, verbose=0, device="cpu")
        if a.init_policy is not None:
            init = PPO.load(str(a.init_policy), device="cpu")
            for what, mine, theirs in (("observation", env.observation_space, init.observation_space),
                                       ("action", env.action_space, init.action_space)):
                if mine.shape != theirs.shape:
                    print(f"--init-policy: {a.init_policy} has {what} shape {theirs.shape}, this scenario {mine.shape} "
                          f"(train it with the overrides of its policy.json)", file=sys.stderr)
                    return 2
            try:
                model.policy.load_state_dict(init.policy.state_dict())
            except RuntimeError as e:
                print(f"--init-policy: {a.init_policy} does not fit this network (--net-arch {a.net_arch}): {e}",
                      file=sys.stderr)
                return 2
            print(f"starting from the weights of {a.init_policy} ({init.num_timesteps} agent-steps)", file=sys.stderr, flush=True)

    def on_term(signum, frame):   # SIGTERM: as Ctrl-C, so the checkpoint below is written
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_term)
    t0 = time.perf_counter()
    try:
        model.learn(total_timesteps=a.timesteps - done_before, callback=Curve(),
                    reset_num_timesteps=not resumed)
    except KeyboardInterrupt:
        save_checkpoint(model, wall_before + time.perf_counter() - t0)
        print(f"interrupted at {model.num_timesteps} agent-steps: checkpoint in {ckpt}; continue with "
              f"python examples/train_vec_ppo.py --resume {out}", file=sys.stderr, flush=True)
        venv.close()
        return 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
    wall = wall_before + time.perf_counter() - t0
    venv.close()
    save_checkpoint(model, wall)
    save_policy(model, out)
    info = {"scenario": str(a.scenario), "overrides": a.override_dict, "fidelity": a.fidelity, "num_envs": a.num_envs,
            "workers": a.workers, "n_agents": venv.n_agents, "timesteps": int(model.num_timesteps), "wall_s": wall,
            "agent_steps_per_s": model.num_timesteps / wall, "resumed": resumed, "max_cycles": a.max_cycles, "seed": a.seed,
            "curve": curve}
    if a.eval_seeds:
        seeds = list(range(EVAL_SEED0, EVAL_SEED0 + a.eval_seeds))

        def pol(o):
            return model.predict(o, deterministic=True)[0]
        ev = {"trained": evaluate(pol, a.scenario, a.override_dict, venv.calibration, seeds, a.max_cycles, a.eval_fidelity),
              "random": evaluate(None, a.scenario, a.override_dict, venv.calibration, seeds, a.max_cycles, a.eval_fidelity)}
        if a.eval_fidelity != a.fidelity:   # the fidelity gap: the same policy at the training fidelity
            ev["trained_at_training_fidelity"] = evaluate(pol, a.scenario, a.override_dict, venv.calibration,
                                                          seeds, a.max_cycles, a.fidelity)
        info["evaluation"] = ev
    with atomic_path(out / "training.json") as tmp:
        Path(tmp).write_text(json.dumps(info, indent=1))
    if not a.no_plot and curve:
        plot_curve(curve, f"PPO, {a.scenario}, {a.fidelity} fidelity, {a.num_envs} copies x {venv.n_agents} agents",
                   out / "learning_curve.png")
    print(json.dumps({k: v for k, v in info.items() if k != "curve"}, indent=1))
    print(f"output: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
