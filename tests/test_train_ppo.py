"""examples/train_ppo.py: a few hundred agent-steps of shared-policy PPO (Stable-Baselines3 over
SuperSuit vector environments) on the hover field with two vehicles; the saved model loads and acts."""
import json

import numpy as np
import pytest
from helpers import load_example

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
pytest.importorskip("supersuit")



def _load():
    return load_example("train_ppo")


def test_train_ppo_smoke(tmp_path, capsys):
    mod = _load()
    out = tmp_path / "ppo"
    rc = mod.main(["--scenario", "hover", "--timesteps", "300", "--n-steps", "64", "--batch-size", "64",
                   "--max-cycles", "40", "--set", "swarm.n_vehicles=2", "--set", "task.reward.alive=1",
                   "--out", str(out), "--no-progress"])
    assert rc == 0
    info = json.loads((out / "training.json").read_text())
    assert info["timesteps"] >= 300 and info["n_vehicles"] == 2
    assert info["episodes"] >= 2            # 40-step episodes of 2 agents: the vector env reset itself
    assert info["mean_episode_return"] is not None and np.isfinite(info["mean_episode_return"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "temp files left behind"
    from stable_baselines3 import PPO
    model = PPO.load(out / "model.zip", device="cpu")
    act, _ = model.predict(np.zeros(info["observation_size"], np.float32), deterministic=True)
    assert act.shape == (3,)
    assert "model:" in capsys.readouterr().out


def test_train_ppo_errors(tmp_path, capsys):
    mod = _load()
    with pytest.raises(SystemExit):
        mod.main(["--timesteps", "0"])
    assert "--timesteps" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        mod.main(["--set", "swarm.n_vehicles"])
    assert "KEY=VALUE" in capsys.readouterr().err
    assert mod.main(["--set", "swarm.n_vehicle=2", "--out", str(tmp_path / "x"), "--no-progress"]) == 2
    assert "swarm.n_vehicle" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
