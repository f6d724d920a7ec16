"""examples/train_vec_ppo.py: shared-policy PPO (Stable-Baselines3) over the vectorised env's agent
adapter at averaged fidelity learns: on the one-vehicle hover field in wrench mode (open-loop
unstable; +1 per second alive, -10 for a crash), the mean return of the agent-episodes rises over
the first 5120 agent-steps (fixed seed). At these settings (learning rate 1e-3, 10 epochs) seeds 0-3
all rose (by 2.2, 3.5, 6.9 and 6.4 from the first two rollouts to the last two, measured 2026-12-23);
at SB3's defaults (3e-4, 5 epochs) only 1 of seeds 0-4 did within 5120 steps: the rise is slow there,
not absent."""
import json

import numpy as np
import pytest
from helpers import load_example

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")


def test_return_rises(tmp_path):
    mod = load_example("train_vec_ppo")
    out = tmp_path / "ppo"
    rc = mod.main(["--scenario", "hover", "--num-envs", "4", "--timesteps", "5120", "--n-steps", "128",
                   "--batch-size", "128", "--max-cycles", "46", "--seed", "2", "--learning-rate", "1e-3", "--n-epochs", "10",
                   "--eval-seeds", "0", "--no-plot",
                   "--set", "control.action_mode=wrench", "--set", "task.reward.alive=1",
                   "--set", "simulation.threads=1", "--out", str(out)])
    assert rc == 0
    info = json.loads((out / "training.json").read_text())
    assert info["fidelity"] == "averaged" and info["timesteps"] >= 5120
    r = [c["mean_return"] for c in info["curve"]]
    assert len(r) == 10 and all(x is not None for x in r)
    first, last = np.mean(r[:2]), np.mean(r[-2:])
    # random wrench actions crash within the 2 s episode (return about -9); the policy learns to survive longer
    assert first < -7.0 and last > first + 2.5, r
    assert (out / "model.zip").stat().st_size > 1000


def test_checkpoint_and_resume(tmp_path):
    """A run checkpoints every --checkpoint-every agent-steps; --resume DIR continues it with its own
    settings to the new --timesteps (its learning curve goes on from the checkpoint's)."""
    mod = load_example("train_vec_ppo")
    out = tmp_path / "ppo"
    args = ["--scenario", "hover", "--num-envs", "2", "--n-steps", "64", "--batch-size", "64",
            "--max-cycles", "46", "--eval-seeds", "0", "--no-plot", "--set", "simulation.threads=1",
            "--checkpoint-every", "128", "--lr-schedule", "linear", "--out", str(out)]
    assert mod.main(args + ["--timesteps", "256"]) == 0
    st = json.loads((out / "checkpoint" / "state.json").read_text())
    assert st["timesteps_done"] == 256 and len(st["curve"]) == 2 and st["args"]["n_steps"] == 64
    assert st["args"]["lr_schedule"] == "linear"
    assert mod.main(["--resume", str(out), "--timesteps", "384", "--no-plot"]) == 0
    info = json.loads((out / "training.json").read_text())
    assert info["resumed"] and info["timesteps"] == 384 and info["num_envs"] == 2
    assert [c["agent_steps"] for c in info["curve"]] == [128, 256, 384]
    pol = json.loads((out / "policy.json").read_text())
    assert pol["scenario"] == "hover" and pol["overrides"] == {"simulation.threads": "1"}
    # nothing left to do, and a directory that is not a run: clear errors
    assert mod.main(["--resume", str(out), "--timesteps", "384"]) == 2
    with pytest.raises(SystemExit):
        mod.main(["--resume", str(tmp_path / "nothing")])


def test_init_policy_starts_from_the_given_weights(tmp_path, capsys):
    """--init-policy: the new run starts from that policy's weights (its first rollout acts with
    them; zero PPO epochs leave them unchanged), and a policy of other spaces is refused."""
    import torch
    from stable_baselines3 import PPO
    mod = load_example("train_vec_ppo")
    base = ["--scenario", "hover", "--num-envs", "2", "--n-steps", "32", "--batch-size", "64", "--max-cycles", "20",
            "--eval-seeds", "0", "--no-plot", "--set", "control.action_mode=wrench", "--set", "simulation.threads=1"]
    assert mod.main(base + ["--timesteps", "64", "--seed", "1", "--out", str(tmp_path / "a")]) == 0
    a = PPO.load(str(tmp_path / "a" / "model.zip"), device="cpu")
    # learning rate ~0: one rollout and one PPO pass that cannot move the weights measurably
    assert mod.main(base + ["--timesteps", "64", "--seed", "7", "--learning-rate", "1e-30", "--n-epochs", "1",
                            "--init-policy", str(tmp_path / "a" / "model.zip"), "--out", str(tmp_path / "b")]) == 0
    assert "starting from the weights of" in capsys.readouterr().err
    b = PPO.load(str(tmp_path / "b" / "model.zip"), device="cpu")
    for (k, x), (_, y) in zip(a.policy.state_dict().items(), b.policy.state_dict().items()):
        assert torch.allclose(x, y, rtol=0, atol=1e-12), k
    # a policy trained for another action mode (drive: 4 actions) does not fit
    assert mod.main(base[:-4] + ["--set", "control.action_mode=drive", "--set", "simulation.threads=1",
                                 "--timesteps", "64", "--init-policy", str(tmp_path / "a" / "model.zip"),
                                 "--out", str(tmp_path / "c")]) == 2
    assert "action shape" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        mod.main(base + ["--init-policy", str(tmp_path / "missing.zip"), "--out", str(tmp_path / "d")])


def test_workers_give_the_same_learning_curve(tmp_path):
    """--workers 2 (the copies in two processes, fwmav_swarm.envs.sharded) trains on the same numbers as
    one process: the same learning curve, row for row, but for the wall time."""
    mod = load_example("train_vec_ppo")
    curves = []
    for w in (1, 2):
        out = tmp_path / f"w{w}"
        assert mod.main(["--scenario", "hover", "--num-envs", "3", "--workers", str(w), "--timesteps", "384",
                         "--n-steps", "64", "--batch-size", "64", "--max-cycles", "30", "--seed", "1", "--eval-seeds", "0",
                         "--no-plot", "--set", "simulation.threads=1", "--out", str(out)]) == 0
        info = json.loads((out / "training.json").read_text())
        assert info["workers"] == w
        curves.append([{k: v for k, v in c.items() if k not in ("wall_s", "agent_steps_per_s")} for c in info["curve"]])
    assert len(curves[0]) == 2 and curves[0] == curves[1]
    assert mod.main(["--scenario", "hover", "--num-envs", "2", "--workers", "3", "--out", str(tmp_path / "x")]) == 2
