"""RLlib's multi-agent API over the vectorised env (fwmav_swarm.envs.rllib_vector): the same numbers
as VecPollinationEnv, RLlib's own env checks, one episode of every copy per RLlib episode (a copy
whose agents have all ended waits instead of resetting), and the errors that name what is wrong."""
import numpy as np
import pytest

pytest.importorskip("ray.rllib")
from fwmav_swarm.envs.rllib_vector import RLlibVecMultiAgentEnv  # noqa: E402
from fwmav_swarm.envs.vector import VecPollinationEnv  # noqa: E402
from fwmav_swarm.pollination.task import Status  # noqa: E402

OV = {"swarm.n_vehicles": 2, "simulation.threads": 1}
CFG = {"scenario": "hover", "num_envs": 3, "max_cycles": 12, "overrides": OV}


def _acts(rng, names, d):
    a = {n: rng.uniform(-0.6, 0.6, d) for n in names}
    for v in a.values():
        v[2] = rng.uniform(0.0, 0.5)     # targets above the pad: the vehicles take off
    return a


def test_equals_the_vector_env_and_ends_with_the_last_agent():
    """Every step's observations and rewards equal VecPollinationEnv's (same seeds and actions);
    agent names c<e>_vehicle_<i>; the episode is truncated for every agent at max_cycles, "__all__"
    then, and no step after it."""
    env = RLlibVecMultiAgentEnv(CFG)
    venv = VecPollinationEnv("hover", num_envs=3, max_cycles=12, overrides=OV)
    obs, infos = env.reset(seed=7)
    o2, info2 = venv.reset(seed=7)
    assert env.agents == ["c0_vehicle_0", "c0_vehicle_1", "c1_vehicle_0", "c1_vehicle_1", "c2_vehicle_0", "c2_vehicle_1"]
    assert [infos[f"c{e}_vehicle_0"]["episode_seed"] for e in range(3)] == [7, 8, 9] == list(info2["seed"])
    for n, (e, i) in env._where.items():
        assert np.array_equal(obs[n], o2[e, i]) and obs[n].dtype == np.float32
        assert env.observation_spaces[n].contains(obs[n])
    rng = np.random.default_rng(1)
    for k in range(12):
        acts = _acts(rng, env.agents, venv.action_dim)
        A = np.zeros((3, 2, venv.action_dim))
        for n, a in acts.items():
            A[env._where[n]] = a
        o, r, te, tr, _ = env.step(acts)
        ob, rw, t1, t2, info = venv.step(A)
        if k < 11:
            for n in o:
                assert np.array_equal(o[n], ob[env._where[n]]) and r[n] == rw[env._where[n]]
            assert not te["__all__"] and not tr["__all__"] and len(env.agents) == 6
    # step 12 truncates every agent (the vector env has reset the copies; the adapter has not)
    assert all(tr[n] and not te[n] for n in env.possible_agents)
    assert tr["__all__"] and not te["__all__"] and env.agents == []
    for n, (e, i) in env._where.items():
        assert np.array_equal(o[n], info["final_observation"][e][i])
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({})


def test_a_copy_whose_agents_ended_waits_for_the_others():
    """autoreset=False: copy 0's agents end (crashed, set by hand) at step 3; copy 0 is not reset, its
    agents leave the episode, copy 1 goes on and the episode ends at max_cycles."""
    env = RLlibVecMultiAgentEnv(dict(CFG, num_envs=2, max_cycles=8))
    env.reset(seed=3)
    rng = np.random.default_rng(2)
    for k in range(8):
        if k == 2:
            env.venv.copies[0].stepper.task.status[:] = Status.CRASHED   # both agents of copy 0 end
        o, r, te, tr, _ = env.step(_acts(rng, env.agents, env.venv.action_dim))
        if k == 2:
            assert te["c0_vehicle_0"] and te["c0_vehicle_1"] and not te["c1_vehicle_0"]
            assert env.agents == ["c1_vehicle_0", "c1_vehicle_1"]
        if 2 < k < 7:
            assert set(o) == {"c1_vehicle_0", "c1_vehicle_1"} and not tr["__all__"]
    assert tr["__all__"] and env.agents == []
    assert env.venv.copies[0].num_cycles == 8          # stepped on, not reset


def test_rllib_env_checks_and_errors():
    from ray.rllib.utils.pre_checks.env import check_multiagent_environments

    env = RLlibVecMultiAgentEnv(dict(CFG, num_envs=2, max_cycles=6))
    check_multiagent_environments(env)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown agent 'vehicle_0'"):
        env.step({"vehicle_0": np.zeros(3)})
    with pytest.raises(ValueError, match=r"actions\[1, 0\] \(copy 1, agent 'vehicle_0'\)"):
        env.step({n: (np.full(3, np.nan) if n == "c1_vehicle_0" else np.zeros(3)) for n in env.agents})
    with pytest.raises(ValueError, match="unknown key.*'scenari'"):
        RLlibVecMultiAgentEnv({"scenari": "hover"})
    with pytest.raises(ValueError, match="num_envs"):
        RLlibVecMultiAgentEnv(dict(CFG, num_envs=0))
    with pytest.raises(ValueError, match="autoreset"):
        VecPollinationEnv("hover", num_envs=1, overrides=OV, autoreset="no")
