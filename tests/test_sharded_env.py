"""The vectorised env over worker processes (fwmav_swarm.envs.sharded): the same numbers as one
VecPollinationEnv of all the copies, bit for bit (autoreset and wind included), errors that name the
copy across the shards, and the adapters on top of it."""
import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from fwmav_swarm.envs.sharded import ShardedVecPollinationEnv, _shard_bounds  # noqa: E402
from fwmav_swarm.envs.vector import VecPollinationEnv  # noqa: E402

# turbulence and gusts: each copy its own wind, so a copy's numbers must not depend on its shard
WINDY = dict(scenario="hover", overrides={"swarm.n_vehicles": 2, "simulation.threads": 1,
                                          "world.wind.turbulence.enabled": True, "world.wind.gusts.enabled": True,
                                          "world.wind.gusts.rate_hz": 1.0, "world.wind.gusts.speed_mps": 0.3})


def _same_infos(a: dict, b: dict) -> bool:
    for k in a:
        if k == "final_observation":
            if not all((u is None and v is None) or (u is not None and v is not None and np.array_equal(u, v))
                       for u, v in zip(a[k], b[k])):
                return False
        elif not np.array_equal(a[k], b[k]):
            return False
    return set(a) == set(b)


def test_shard_bounds_cover_the_copies():
    assert _shard_bounds(5, 2) == [(0, 3), (3, 5)]
    assert _shard_bounds(4, 4) == [(0, 1), (1, 2), (2, 3), (3, 4)]
    assert _shard_bounds(7, 1) == [(0, 7)]


def test_sharded_equals_one_vectorised_env():
    """E = 3 copies in 2 workers (2 + 1) against one VecPollinationEnv of 3 copies, 40 steps with a
    truncation and autoreset at step 25, in turbulence and gusts: observations, rewards, terminations,
    truncations, every info (final observations, seeds, status) and the true state, bitwise; then a
    reset without a seed (each copy's own next seed) and 5 more steps."""
    E, max_cycles = 3, 25
    one = VecPollinationEnv(num_envs=E, max_cycles=max_cycles, **WINDY)
    sh = ShardedVecPollinationEnv(num_envs=E, workers=2, max_cycles=max_cycles, calibration=one.calibration, **WINDY)
    try:
        assert (sh.obs_size, sh.action_dim, sh.n_agents, sh.max_cycles) == (one.obs_size, one.action_dim, one.n_agents, one.max_cycles)
        oa, ia = one.reset(seed=[11, 5, 123])
        ob, ib = sh.reset(seed=[11, 5, 123])
        assert np.array_equal(oa, ob) and np.array_equal(ia["seed"], ib["seed"])
        assert np.array_equal(one.homes, sh.homes)
        rng = np.random.default_rng(0)
        resets = 0
        for k in range(45):
            if k == 40:
                oa, _ = one.reset()
                ob, _ = sh.reset()
                assert np.array_equal(oa, ob)
            A = rng.uniform(-0.6, 0.6, (E, one.n_agents, one.action_dim))
            A[..., 2] = rng.uniform(-0.3, 0.5, (E, one.n_agents))
            ra, rb = one.step(A), sh.step(A)
            for x, y in zip(ra[:4], rb[:4]):
                assert x.dtype == y.dtype and np.array_equal(x, y), k
            assert _same_infos(ra[4], rb[4]), k
            assert np.array_equal(one.active, sh.active) and np.array_equal(one.num_cycles, sh.num_cycles)
            resets += int(ra[4]["reset"].sum())
        assert resets >= E                                           # every copy autoreset at least once
        assert np.array_equal(one.state(), sh.state())
        assert len(sh.worker_step_s) == 2 and all(s > 0 for s in sh.worker_step_s)
    finally:
        sh.close()
        one.close()


def test_sharded_errors_name_the_copy_and_closed_env():
    sh = ShardedVecPollinationEnv(num_envs=3, workers=2, max_cycles=10, **WINDY)
    try:
        with pytest.raises(RuntimeError, match="reset"):
            sh.step(np.zeros((3, 2, sh.action_dim)))
        sh.reset(seed=0)
        A = np.zeros((3, 2, sh.action_dim))
        A[2, 1, 0] = np.nan                                          # copy 2 lives in the second worker
        with pytest.raises(ValueError, match=r"actions\[2, 1\] \(copy 2"):
            sh.step(A)
        with pytest.raises(ValueError, match="expected shape"):
            sh.step(np.zeros((2, 2, sh.action_dim)))
        with pytest.raises(ValueError, match="targets_m"):
            sh.waypoint_actions(np.zeros((3, 2)))
        obs, rew, *_ = sh.step(np.zeros((3, 2, sh.action_dim)))     # the env still works after the errors
        assert obs.shape == (3, 2, sh.obs_size) and np.isfinite(rew).all()
    finally:
        sh.close()
    sh.close()                                                       # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        sh.reset(seed=0)


@pytest.mark.parametrize("bad", [0, 4, 1.5, True])
def test_sharded_rejects_bad_worker_counts(bad):
    with pytest.raises(ValueError, match="workers"):
        ShardedVecPollinationEnv(num_envs=3, workers=bad, **WINDY)


def test_agent_vec_env_on_sharded_env():
    """The SB3 adapter takes the sharded env as it takes a VecPollinationEnv: the same flat arrays."""
    pytest.importorskip("stable_baselines3")
    from fwmav_swarm.envs.vector import AgentVecEnv
    one = VecPollinationEnv(num_envs=2, max_cycles=8, **WINDY)
    sh = ShardedVecPollinationEnv(num_envs=2, workers=2, max_cycles=8, calibration=one.calibration, **WINDY)
    a, b = AgentVecEnv(one, seed=4), AgentVecEnv(sh, seed=4)
    try:
        assert np.array_equal(a.reset(), b.reset())
        rng = np.random.default_rng(1)
        for _ in range(10):
            act = rng.uniform(-0.5, 0.5, (a.num_envs, one.action_dim))
            a.step_async(act)
            b.step_async(act)
            ra, rb = a.step_wait(), b.step_wait()
            for x, y in zip(ra[:3], rb[:3]):
                assert np.array_equal(x, y)
            assert [sorted(d) for d in ra[3]] == [sorted(d) for d in rb[3]]
    finally:
        b.close()
        a.close()


def test_gymnasium_adapter_on_sharded_env():
    """GymAgentVectorEnv over the sharded env gives what it gives over one VecPollinationEnv."""
    pytest.importorskip("gymnasium")
    from fwmav_swarm.envs.vector import GymAgentVectorEnv
    one = VecPollinationEnv(num_envs=2, max_cycles=6, **WINDY)
    sh = ShardedVecPollinationEnv(num_envs=2, workers=2, max_cycles=6, calibration=one.calibration, **WINDY)
    a, b = GymAgentVectorEnv(one), GymAgentVectorEnv(sh)
    try:
        oa, _ = a.reset(seed=9)
        ob, _ = b.reset(seed=9)
        assert np.array_equal(oa, ob)
        rng = np.random.default_rng(2)
        for _ in range(8):                                           # through the copies' autoreset
            act = rng.uniform(-0.5, 0.5, (a.num_envs, one.action_dim))
            ra, rb = a.step(act), b.step(act)
            for x, y in zip(ra[:4], rb[:4]):
                assert np.array_equal(x, y)
    finally:
        b.close()
        a.close()
