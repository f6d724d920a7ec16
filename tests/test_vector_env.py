"""Vectorised pollination env (fwmav_swarm.envs.vector): E copies in one engine equal E separate
PettingZoo envs with the same seeds and actions (bitwise), per-copy autoreset, invalid actions named
by copy and agent, and the SB3 / Gymnasium adapters (every agent of every copy one sub-env)."""
import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from fwmav_swarm.envs import pollination_v0  # noqa: E402
from fwmav_swarm.envs.vector import VecPollinationEnv  # noqa: E402

SMALL = dict(scenario="hover", overrides={"swarm.n_vehicles": 2, "simulation.threads": 1})
# the same field in turbulence and gusts (each copy its own wind: WindField.at_many over the copies)
WINDY = dict(scenario="hover", overrides={**SMALL["overrides"], "world.wind.steady_mps": [0.2, 0.1, 0.0],
                                          "world.wind.turbulence.enabled": True, "world.wind.gusts.enabled": True,
                                          "world.wind.gusts.rate_hz": 1.0, "world.wind.gusts.speed_mps": 0.3})


def _actions(rng, E, N, d, k):
    """Waypoint actions that take off (targets 0.6-1.4 m up) and wander, different per copy and agent."""
    a = rng.uniform(-0.6, 0.6, (E, N, d))
    a[..., 2] = rng.uniform(-0.3, 0.5, (E, N))
    return a


@pytest.mark.parametrize("field", [SMALL, WINDY], ids=["still", "windy"])
def test_vector_equals_separate_pettingzoo_envs(field):
    """E = 3 copies over 40 steps (take-off, flight, a truncation and autoreset at step 25) against three
    ParallelEnvs stepped with the same seeds and actions: observations, rewards, terminations,
    truncations, the true state and the engine state all bitwise equal (in still air, and in
    turbulence and gusts, each copy with its own)."""
    E, T, max_cycles = 3, 40, 25
    seeds = [11, 5, 123]
    venv = VecPollinationEnv(num_envs=E, max_cycles=max_cycles, **field)
    envs = [pollination_v0.parallel_env(max_cycles=max_cycles, calibration=venv.copies[0].calibration, **field)
            for _ in range(E)]
    obs, info = venv.reset(seed=seeds)
    N, d = venv.n_agents, venv.action_dim
    ags = venv.possible_agents
    for e, env in enumerate(envs):
        o, _ = env.reset(seed=seeds[e])
        assert np.array_equal(obs[e], np.stack([o[a] for a in ags]))
    rng = np.random.default_rng(0)
    resets = 0
    for k in range(T):
        A = _actions(rng, E, N, d, k)
        obs, rew, term, trunc, info = venv.step(A)
        for e, env in enumerate(envs):
            o, r, te, tr, inf = env.step({a: A[e, i] for i, a in enumerate(ags) if a in env.agents})
            for i, a in enumerate(ags):
                if a in r:
                    assert rew[e, i] == r[a] and term[e, i] == te[a] and trunc[e, i] == tr[a], (k, e, a)
                else:
                    assert rew[e, i] == 0.0 and not term[e, i] and not trunc[e, i]
            if not env.agents:   # the PettingZoo env is over: the copy reset itself
                assert info["reset"][e]
                assert np.array_equal(info["final_observation"][e], np.stack([o[a] for a in ags]))
                o, _ = env.reset()
                resets += 1
                assert info["episode_seed"][e] == env.episode_seed
            else:
                assert not info["reset"][e]
            assert np.array_equal(obs[e], np.stack([o[a] for a in ags])), (k, e)
            assert np.array_equal(venv.copies[e].state(), env.state())
            assert np.array_equal(venv.slices[e].pos, env.stepper.swarm.pos)
            assert np.array_equal(venv.slices[e].T_case, env.stepper.swarm.T_case)
    assert resets == E   # every copy truncated at step 25 and went on
    assert venv.engine_calls == T


def test_one_copy_equals_the_pettingzoo_env():
    """E = 1 (the bench's first row) is the PettingZoo env: 12 steps bitwise equal."""
    venv = VecPollinationEnv(num_envs=1, max_cycles=30, **SMALL)
    env = pollination_v0.parallel_env(max_cycles=30, calibration=venv.copies[0].calibration, **SMALL)
    obs, _ = venv.reset(seed=4)
    o, _ = env.reset(seed=4)
    ags = venv.possible_agents
    assert np.array_equal(obs[0], np.stack([o[a] for a in ags]))
    rng = np.random.default_rng(1)
    for k in range(12):
        A = _actions(rng, 1, venv.n_agents, venv.action_dim, k)
        obs, rew, _, _, _ = venv.step(A)
        o, r, _, _, _ = env.step({a: A[0, i] for i, a in enumerate(ags)})
        assert np.array_equal(obs[0], np.stack([o[a] for a in ags])) and rew[0].tolist() == [r[a] for a in ags]


def test_copies_out_of_step_equal_separate_envs():
    """Copy 0 ends at step 4 (its agents crashed by hand, in it and in its PettingZoo twin) and
    starts again while copy 1 goes on: from then on the copies take their mocap frames at different
    substeps (batched frames, fits and yaw unwrapping over copies out of step), and both still equal
    their PettingZoo twins bitwise for 30 more steps."""
    from fwmav_swarm.pollination.task import Status
    E, seeds = 2, [3, 8]
    venv = VecPollinationEnv(num_envs=E, max_cycles=60, **SMALL)
    envs = [pollination_v0.parallel_env(max_cycles=60, calibration=venv.copies[0].calibration, **SMALL)
            for _ in range(E)]
    venv.reset(seed=seeds)
    for e, env in enumerate(envs):
        env.reset(seed=seeds[e])
    N, d, ags = venv.n_agents, venv.action_dim, venv.possible_agents
    rng = np.random.default_rng(2)
    for k in range(34):
        if k == 4:
            venv.copies[0].stepper.task.status[:] = Status.CRASHED
            envs[0].stepper.task.status[:] = Status.CRASHED
        A = _actions(rng, E, N, d, k)
        obs, rew, term, trunc, info = venv.step(A)
        for e, env in enumerate(envs):
            o, r, te, tr, _ = env.step({a: A[e, i] for i, a in enumerate(ags) if a in env.agents})
            for i, a in enumerate(ags):
                assert rew[e, i] == r.get(a, 0.0) and term[e, i] == te.get(a, False), (k, e, a)
            if not env.agents:
                assert info["reset"][e]
                o, _ = env.reset()
            assert np.array_equal(obs[e], np.stack([o[a] for a in ags])), (k, e)
            assert np.array_equal(venv.copies[e].state(), env.state()), (k, e)
    assert venv.copies[0].num_cycles == 29 and venv.copies[1].num_cycles == 34
    assert venv.copies[0].stepper.k_sub != venv.copies[1].stepper.k_sub


def test_done_copy_does_not_stall_others():
    """All agents of copy 0 crash (status set by hand) after 3 steps: copy 0 reports the terminations
    and starts a new episode in the same step; copy 1 carries on with its episode."""
    from fwmav_swarm.pollination.task import Status
    venv = VecPollinationEnv(num_envs=2, max_cycles=20, **SMALL)
    venv.reset(seed=[0, 1])
    A = np.zeros((2, venv.n_agents, venv.action_dim))
    A[..., 2] = 0.5
    for k in range(3):
        _, _, term, trunc, info = venv.step(A)
        assert not info["reset"].any() and not term.any() and not trunc.any()
    seed0 = venv.copies[0].episode_seed
    venv.copies[0].stepper.task.status[:] = Status.CRASHED
    _, rew, term, trunc, info = venv.step(A)
    assert info["reset"].tolist() == [True, False]
    assert term[0].all() and not term[1].any() and not trunc.any()
    assert venv.copies[0].num_cycles == 0 and venv.copies[1].num_cycles == 4
    assert venv.copies[0].episode_seed != seed0 and venv.active.all()
    # one agent of copy 1 ends: its reward and actions are masked, the copy goes on
    venv.copies[1].stepper.task.status[1] = Status.CRASHED
    _, rew, term, trunc, info = venv.step(A)
    assert term[1].tolist() == [False, True] and not info["reset"].any()
    assert venv.active[1].tolist() == [True, False]
    A[1, 1] = np.nan                                    # ignored: that agent has ended
    _, rew, term, trunc, info = venv.step(A)
    assert rew[1, 1] == 0.0 and not term[1, 1]


def test_invalid_actions_name_copy_and_agent():
    venv = VecPollinationEnv(num_envs=2, max_cycles=5, **SMALL)
    with pytest.raises(RuntimeError, match="reset"):
        venv.step(np.zeros((2, 2, 3)))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2, 3\)"):
        venv.step(np.zeros((2, 3)))
    A = np.zeros((2, 2, 3))
    A[1, 0, 2] = np.nan
    with pytest.raises(ValueError, match=r"copy 1, agent 'vehicle_0'"):
        venv.step(A)
    A[1, 0, 2] = np.inf
    with pytest.raises(ValueError, match=r"copy 1, agent 'vehicle_0'"):
        venv.step(A)
    with pytest.raises(ValueError, match="num_envs"):
        VecPollinationEnv(num_envs=0, **SMALL)
    fresh = VecPollinationEnv(num_envs=3, max_cycles=5, **SMALL)
    _, info = fresh.reset()                       # no seed: simulation.seed + e, never E equal copies
    assert info["seed"].tolist() == [0, 1, 2]
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])


def test_sb3_vecenv_adapter():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env  # noqa: F401
    from stable_baselines3.common.vec_env import VecEnv
    from fwmav_swarm.envs.vector import AgentVecEnv
    venv = AgentVecEnv(VecPollinationEnv(num_envs=2, max_cycles=4, **SMALL), seed=3)
    assert isinstance(venv, VecEnv) and venv.num_envs == 4
    obs = venv.reset()
    assert obs.shape == (4, venv.observation_space.shape[0]) and obs.dtype == np.float32
    for k in range(4):
        obs, rew, done, infos = venv.step(np.zeros((4, 3), np.float32))
    assert done.all() and all(i["TimeLimit.truncated"] for i in infos)
    assert all("terminal_observation" in i for i in infos)
    assert rew.shape == (4,)


def test_gymnasium_vector_adapter():
    import gymnasium
    from fwmav_swarm.envs.vector import GymAgentVectorEnv
    g = GymAgentVectorEnv(VecPollinationEnv(num_envs=2, max_cycles=3, **SMALL))
    assert isinstance(g, gymnasium.vector.VectorEnv) and g.num_envs == 4
    obs, info = g.reset(seed=7)
    assert g.observation_space.contains(obs)
    for _ in range(3):
        obs, rew, term, trunc, info = g.step(g.action_space.sample())
    assert trunc.all() and not term.any() and info["_final_obs"].all()


def test_vector_equals_separate_envs_averaged():
    """The same equality at averaged fidelity (AveragedSwarm rows of one E x N array)."""
    ov = {**SMALL["overrides"], "simulation.fidelity": "averaged"}
    E, T = 2, 30
    venv = VecPollinationEnv("hover", num_envs=E, max_cycles=20, overrides=ov)
    envs = [pollination_v0.parallel_env("hover", max_cycles=20, overrides=ov, calibration=venv.copies[0].calibration)
            for _ in range(E)]
    obs, _ = venv.reset(seed=[4, 9])
    for e, env in enumerate(envs):
        env.reset(seed=[4, 9][e])
    rng = np.random.default_rng(1)
    ags = venv.possible_agents
    for k in range(T):
        A = _actions(rng, E, venv.n_agents, venv.action_dim, k)
        obs, rew, term, trunc, info = venv.step(A)
        for e, env in enumerate(envs):
            o, r, te, tr, _ = env.step({a: A[e, i] for i, a in enumerate(ags) if a in env.agents})
            if not env.agents:
                o, _ = env.reset()
            assert np.array_equal(obs[e], np.stack([o[a] for a in ags])), (k, e)
            assert all(rew[e, i] == r[a] for i, a in enumerate(ags) if a in r)


@pytest.mark.parametrize("N,k", [(20, 4), (5, 4), (3, 4), (2, 1), (30, 8), (64, 6)])
def test_neighbour_blocks_batched_equal_kdtree(N, k):
    """The vehicles block, computed for E copies at once from all pairs, equals a per-copy k-d tree
    query (the path above BRUTE_FORCE_MAX_AGENTS agents): random positions, some agents dead, a copy
    with one live agent and one with none."""
    from fwmav_swarm.envs.observations import Layout, _vehicle_block_kdtree, _vehicle_blocks
    L = Layout(2, 3, k)
    rng = np.random.default_rng(N)
    E = 6
    pos = rng.uniform(0, 5, (E, N, 3))
    vel = rng.normal(size=(E, N, 3))
    alive = rng.random((E, N)) > 0.3
    alive[1] = False
    alive[2] = False
    alive[2, 0] = True
    got = _vehicle_blocks(L, pos, vel, alive)
    for e in range(E):
        assert np.array_equal(got[e], _vehicle_block_kdtree(L, pos[e], vel[e], alive[e])), e


def test_nearest_in_groups_equals_sorted_reference():
    """The C++ K-nearest selection behind the flower and vehicle rows (cpp/include/fwmav/neighbours.hpp)
    against a NumPy lexsort of every candidate by (preferred first, squared distance, index): groups of
    points on a grid (many exact ties) and at random, self excluded, dead points skipped, per-row limits."""
    from fwmav_swarm import _engine
    rng = np.random.default_rng(11)
    E, C, K = 5, 12, 4
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(3.0), [0.0], indexing="ij"), -1).reshape(-1, 3)
    pts = np.concatenate([grid, grid + 0.5, rng.uniform(0, 3, (C, 3)), grid, rng.uniform(0, 3, (C, 3))])
    R = E * C
    query = pts.copy()
    start = np.repeat(np.arange(E) * C, C)
    self_ = np.tile(np.arange(C), E)
    ok = rng.random(E * C) > 0.25
    prefer = rng.random((R, C)) > 0.5
    limit = rng.integers(0, K + 2, R)
    for use_self, use_ok, use_pref, use_lim in [(0, 0, 0, 0), (1, 1, 0, 1), (0, 0, 1, 0), (1, 1, 1, 1)]:
        got = _engine.nearest_in_groups(query, pts, start, C, self=self_ if use_self else None,
                                        point_ok=ok.astype(np.uint8) if use_ok else None,
                                        prefer=prefer.astype(np.uint8) if use_pref else None,
                                        limit=limit if use_lim else None, k=K)
        for r in range(R):
            j = np.arange(C)
            keep = np.ones(C, bool)
            if use_self:
                keep &= j != self_[r]
            if use_ok:
                keep &= ok[start[r] + j]
            j = j[keep]
            d2 = ((pts[start[r] + j] - query[r]) ** 2).sum(1)
            rank = (~prefer[r, j]).astype(int) if use_pref else np.zeros(len(j), int)
            order = j[np.lexsort((j, d2, rank))]
            n = min(K, len(order), limit[r] if use_lim else K)
            want = np.full(K, -1)
            want[:n] = order[:n]
            assert np.array_equal(got[r], want), (use_self, use_ok, use_pref, use_lim, r, got[r], want)
    # large calls run on threads (from 40 000 pairs): the same rows as small one-thread calls
    G, C2 = 40, 64
    big_pts = rng.integers(0, 6, (G * C2, 3)).astype(float)             # many exact ties
    big_q = rng.integers(0, 6, (G * 50, 3)).astype(float)
    big_start = np.repeat(np.arange(G) * C2, 50)
    big_pref = (rng.random((G * 50, C2)) > 0.5).astype(np.uint8)
    whole = _engine.nearest_in_groups(big_q, big_pts, big_start, C2, K, prefer=big_pref)
    parts = np.concatenate([_engine.nearest_in_groups(big_q[a:a + 50], big_pts, big_start[a:a + 50], C2, K,
                                                      prefer=big_pref[a:a + 50]) for a in range(0, G * 50, 50)])
    assert np.array_equal(whole, parts)
    with pytest.raises(ValueError, match="start"):
        _engine.nearest_in_groups(query, pts, start + 1, C, k=K)


@pytest.mark.parametrize("order", ["nearest", "useful"])
def test_flower_rows_equal_numpy_twin(order):
    """The observations' flower rows filled in C++ (`ObservationBuilder._flowers`) against their NumPy
    twin, bitwise: E = 4 copies of the pollination field with flowers part pollinated, part emptied,
    some vehicles carrying pollen (so that the useful flags and the useful-first order vary), in both
    flower orders; more flower slots than flowers in a second, small field."""
    venv = VecPollinationEnv("pollination", num_envs=4, max_cycles=20,
                             overrides={"env.flower_order": order, "simulation.fidelity": "averaged"})
    venv.reset(seed=3)
    task, b = venv.task, venv.copies[0].obs_builder
    rng = np.random.default_rng(0)
    F = task.flowers.n
    task.flower_pollinated[rng.random(F) < 0.3] = True
    task.flower_pollen[rng.random(F) < 0.3] = 0.0
    task.load[rng.random(len(task.load)) < 0.4, 0] = 1.0
    pos = rng.uniform([0, 0, 0.2], [6, 6, 1.5], (len(task.load), 3))
    got = b._flowers(task, pos)
    assert got.shape == (len(pos), b.layout.k_flowers, b.layout.flower_width)
    assert np.array_equal(got, b._flowers_numpy(task, pos))
    u = got[:, :, 6]
    if order == "useful":
        assert (np.diff(u, axis=1) <= 0).all()                       # the useful ones first
    else:
        assert u.any() and not u.all()                               # useful flags of both kinds


def test_flower_rows_with_fewer_flowers_than_slots():
    venv = VecPollinationEnv("hover", num_envs=2, max_cycles=20, overrides={"swarm.n_vehicles": 2})
    venv.reset(seed=1)
    task, b = venv.task, venv.copies[0].obs_builder
    pos = np.random.default_rng(1).uniform(0, 2, (len(task.load), 3))
    got = b._flowers(task, pos)
    assert np.array_equal(got, b._flowers_numpy(task, pos))
    if task._n_flowers < b.layout.k_flowers:
        assert not got[:, task._n_flowers:].any()                    # the empty slots stay zero
