"""examples/train_vec_ppo.py: shared-policy PPO (Stable-Baselines3) over the vectorised env's agent
adapter at averaged fidelity learns: on the one-vehicle hover field in wrench mode (open-loop
unstable; +1 per second alive, -10 for a crash), the mean return of the agent-episodes rises over
the first 5120 agent-steps (fixed seed)."""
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
                   "--batch-size", "128", "--max-cycles", "46", "--seed", "0", "--eval-seeds", "0", "--no-plot",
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
