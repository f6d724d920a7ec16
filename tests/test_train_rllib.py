"""examples/train_rllib.py: one short PPO iteration with a shared policy on pollination_v0 (hover
scenario, 2 vehicles) through RLlib's PettingZoo wrapper, with one environment runner on a local
Ray instance (2 CPUs, started once for this module); plus its usage errors."""
import json

import pytest
from helpers import load_example


def _load():
    return load_example("train_rllib")




def test_one_iteration_trains_the_shared_policy(ray_local, tmp_path):
    mod = _load()
    out = tmp_path / "out"
    rc = mod.main(["--scenario", "hover", "--set", "swarm.n_vehicles=2", "--set", "task.reward.alive=1",
                   "--num-env-runners", "1", "--iterations", "1", "--train-batch-size", "128",
                   "--minibatch-size", "64", "--num-epochs", "1", "--max-cycles", "40", "--hidden", "16",
                   "--out", str(out)])
    assert rc == 0
    info = json.loads((out / "training.json").read_text())
    assert info["num_env_runners"] == 1 and info["policy"] == "shared" and len(info["history"]) == 1
    h = info["history"][0]
    assert h["env_steps_sampled"] >= 128 and isinstance(h["env_steps_sampled"], int)     # counts as integers
    assert isinstance(h["episodes"], int) and all(isinstance(v, int) for v in h["agent_steps_sampled"].values())
    # two vehicles act on every env step, both through the one shared policy, which was trained
    agents = h["agent_steps_sampled"]
    assert set(agents) == {"vehicle_0", "vehicle_1"} and min(agents.values()) > 0
    assert h["policy_steps_sampled"] == {"shared": sum(agents.values())}
    assert h["policies_trained"] == ["shared"]
    assert h["episodes"] >= 1 and h["episode_return_mean"] is not None
    assert any((out / "checkpoint").iterdir())


def test_one_iteration_on_the_vectorised_env(ray_local, tmp_path):
    """--num-envs 2: two copies of the 2-vehicle hover scenario in one engine per runner; all four
    agents (c<e>_vehicle_<i>) act through the one shared policy, which is trained."""
    mod = _load()
    out = tmp_path / "out"
    rc = mod.main(["--scenario", "hover", "--set", "swarm.n_vehicles=2", "--set", "task.reward.alive=1",
                   "--num-envs", "2", "--num-env-runners", "1", "--iterations", "1", "--train-batch-size", "128",
                   "--minibatch-size", "64", "--num-epochs", "1", "--max-cycles", "20", "--hidden", "16",
                   "--out", str(out)])
    assert rc == 0
    info = json.loads((out / "training.json").read_text())
    assert info["num_envs"] == 2
    h = info["history"][0]
    agents = h["agent_steps_sampled"]
    assert set(agents) == {"c0_vehicle_0", "c0_vehicle_1", "c1_vehicle_0", "c1_vehicle_1"} and min(agents.values()) > 0
    assert h["policy_steps_sampled"] == {"shared": sum(agents.values())}
    assert h["policies_trained"] == ["shared"] and h["episodes"] >= 1


def test_usage_errors(tmp_path, capsys):
    mod = _load()
    with pytest.raises(SystemExit):
        mod.main(["--num-env-runners", "-1"])
    with pytest.raises(SystemExit):
        mod.main(["--num-envs", "-1"])
    assert mod.main(["--set", "swarm.n_vehicles=0", "--out", str(tmp_path / "o")]) == 2
    assert "swarm.n_vehicles" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
