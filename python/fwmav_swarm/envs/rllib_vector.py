"""RLlib's multi-agent API over the vectorised environment: `RLlibVecMultiAgentEnv` (docs/env.md).

    from fwmav_swarm.envs.rllib_vector import RLlibVecMultiAgentEnv
    env = RLlibVecMultiAgentEnv({"scenario": "hover", "num_envs": 8, "max_cycles": 230,
                                 "overrides": {"swarm.n_vehicles": 4}})
    obs, infos = env.reset(seed=0)             # {"c0_vehicle_0": (obs_size,) float32, ...}
    obs, rew, term, trunc, infos = env.step({agent: action for agent in env.agents})

One RLlib `MultiAgentEnv` whose agents are every vehicle of E copies of the scenario
(`envs.vector.VecPollinationEnv`), named "c<e>_<agent>" (copy e, agent as in the PettingZoo env:
"c3_vehicle_0"). A step advances all E x N vehicles in ONE engine call, so an RLlib env runner gets
the batched engine (and the averaged fidelity level) without RLlib's own env vectorisation, which its
multi-agent runners do not have. Map every agent to one policy for parameter sharing.

Episodes: RLlib's episode is one episode of every copy. A copy whose agents have all ended does not
reset (VecPollinationEnv(autoreset=False)): its agents have left the episode, and the others go on;
the episode ends ("__all__") when no agent of any copy is left, which is at the latest the step at
which max_cycles truncates them all. Copy e's episode seed is seed + e (as VecPollinationEnv.reset).
An agent that has ended gets no further observations, as RLlib expects; actions for it are ignored.
"""
from __future__ import annotations

import numpy as np
from ray.rllib.env.multi_agent_env import MultiAgentEnv

from .vector import VecPollinationEnv

_KEYS = ("scenario", "num_envs", "max_cycles", "overrides", "calibration", "seed")


def agent_name(e: int, agent: str) -> str:
    """The RLlib agent id of `agent` (a PettingZoo agent name) in copy e."""
    return f"c{e}_{agent}"


class RLlibVecMultiAgentEnv(MultiAgentEnv):
    """E copies of the pollination environment as one RLlib multi-agent env (module docstring).

    config (RLlib's env_config): scenario (name, path or Scenario; default "pollination"), num_envs
    (E >= 1, default 1), max_cycles, overrides (dotted scenario keys), calibration, seed (the first
    reset's seed when reset() gets none; default: the scenario's simulation.seed)."""

    def __init__(self, config: dict | None = None):
        super().__init__()
        cfg = dict(config or {})
        unknown = sorted(set(cfg) - set(_KEYS))
        if unknown:
            raise ValueError(f"env_config: unknown key(s) {unknown}; allowed: {', '.join(_KEYS)}")
        self.venv = VecPollinationEnv(cfg.get("scenario", "pollination"), num_envs=cfg.get("num_envs", 1),
                                      max_cycles=cfg.get("max_cycles"), overrides=cfg.get("overrides"),
                                      calibration=cfg.get("calibration"), autoreset=False)
        self._first_seed = cfg.get("seed")
        v = self.venv
        self._names = [[agent_name(e, a) for a in v.possible_agents] for e in range(v.num_envs)]
        self.possible_agents = [n for row in self._names for n in row]
        self._where = {n: (e, i) for e, row in enumerate(self._names) for i, n in enumerate(row)}
        self.agents = []
        self.observation_spaces = {n: v.single_observation_space for n in self.possible_agents}
        self.action_spaces = {n: v.single_action_space for n in self.possible_agents}
        self.observation_space = v.single_observation_space   # RLlib's old API stack reads these
        self.action_space = v.single_action_space

    def _live(self) -> list:
        """The agents still in the episode (possible_agents is in copy-major order, as venv.active)."""
        return [self.possible_agents[k] for k in np.flatnonzero(self.venv.active.ravel())]

    def reset(self, *, seed=None, options=None):
        if seed is None and self._first_seed is not None:
            seed, self._first_seed = self._first_seed, None
        obs, info = self.venv.reset(seed=seed)
        self.agents = self._live()
        seeds = info["seed"]
        return ({n: obs[self._where[n]] for n in self.agents},
                {n: {"copy": self._where[n][0], "episode_seed": int(seeds[self._where[n][0]])} for n in self.agents})

    def step(self, action_dict: dict):
        v = self.venv
        if not self.agents:
            raise RuntimeError("the episode is over (no agents left): call reset()")
        A = np.zeros((v.num_envs, v.n_agents, v.action_dim))
        for n, a in action_dict.items():
            where = self._where.get(n)
            if where is None:
                raise ValueError(f"action_dict: unknown agent {n!r}; agents are {self.possible_agents[0]} ... "
                                 f"{self.possible_agents[-1]}")
            A[where] = a
        before = self.agents
        obs, rew, term, trunc, info = v.step(A)
        o, r, te, tr, inf = {}, {}, {}, {}, {}
        for n in before:
            w = self._where[n]
            o[n] = obs[w]
            r[n] = float(rew[w])
            te[n] = bool(term[w])
            tr[n] = bool(trunc[w])
            inf[n] = {"status": int(info["status"][w])}
        self.agents = self._live()
        over = not self.agents
        tr["__all__"] = over and any(tr[n] for n in before)   # the last agents were truncated (max_cycles)
        te["__all__"] = over and not tr["__all__"]
        return o, r, te, tr, inf

    def close(self):
        self.venv.close()
