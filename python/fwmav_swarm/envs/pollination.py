"""The pollination task as a PettingZoo ParallelEnv (public entry points: `fwmav_swarm.envs.pollination_v0`).

One `step` is one control period (`Scenario.control_dt`, one wing beat by default) for every agent:
actions -> drive commands for all agents at once (`actions.ActionMapper`), then
`pollination.stepper.PeriodStepper.advance` (the same per-period core as `fwmav-swarm run`: one batched engine call
over all vehicles, mocap frames from its snapshots, the task model on the stroke-averaged velocity), then
observations from the sensed state (`observations.ObservationBuilder`). Nothing loops over agents
except building the per-agent dicts.
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..pollination.stepper import PeriodStepper, calibrate, vehicle_hash
from ..pollination.scenario import Scenario, controller_config, load_scenario, scenario_from_dict
from ..pollination.task import Status, generate_flowers
from .actions import ACTION_DIMS, ActionMapper
from .observations import Layout, ObservationBuilder

RENDER_MODES = ("human", "rgb_array")
_CALIBRATIONS: dict = {}   # one calibration per (vehicle, variation seed, vehicle count) and process


def cached_calibration(scn: Scenario, vehicle):
    """The scenario's calibration (pollination.stepper.calibrate), computed once per process for the same vehicle
    file contents, variation seed and vehicle count."""
    key = (vehicle_hash(vehicle), scn.variation_seed, scn.swarm.n_vehicles, scn.dt)
    if key not in _CALIBRATIONS:
        _CALIBRATIONS[key] = calibrate(scn, vehicle, None, False, lambda msg: None)
    return _CALIBRATIONS[key]


def _load(scenario, overrides: dict) -> Scenario:
    if isinstance(scenario, Scenario):
        if not overrides:
            return scenario
        return scenario_from_dict(scenario.to_dict(), overrides, source_path=scenario.source_path or "<scenario>")
    if not isinstance(scenario, (str, Path)):
        raise TypeError(f"scenario: expected a shipped scenario name, a path to a YAML file or a Scenario, got {scenario!r}")
    return load_scenario(scenario, overrides)


def motors_on(mode: str, ctl, task) -> np.ndarray:
    """The observations' motors-on flag per agent (float): in waypoint and velocity mode the
    controller's phase (off on the pad until a take-off command), else alive."""
    if mode in ("waypoint", "velocity"):
        return (ctl.phase != ctl.OFF).astype(float)
    return task.alive.astype(float)


class PollinationEnv(ParallelEnv):
    """Parallel pollination environment; see docs/env.md for spaces, scaling and rewards."""

    metadata = {"name": "pollination_v0", "render_modes": list(RENDER_MODES), "is_parallelizable": True,
                "render_fps": 23}

    def __init__(self, scenario: str | Path | Scenario = "pollination", max_cycles: int | None = None,
                 render_mode: str | None = None, overrides: dict | None = None, calibration=None, *,
                 _like: "PollinationEnv | None" = None, **more_overrides):
        if overrides is not None and not isinstance(overrides, dict):
            raise TypeError(f"overrides: expected a mapping of dotted scenario keys to values, got {overrides!r}")
        ov = dict(overrides or {})
        ov.update(more_overrides)
        scn = _load(scenario, ov)
        controller_config(scn)   # raises ScenarioError for bad control.pid / control.sensing names
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode: {render_mode!r}; allowed: None, {', '.join(RENDER_MODES)}")
        if max_cycles is None:
            max_cycles = scn.env.max_cycles if scn.env.max_cycles is not None else max(1, scn.n_control_steps)
        if isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) or max_cycles < 1:
            raise ValueError(f"max_cycles: expected a positive integer number of environment steps, got {max_cycles!r}")
        # reset(seed) re-seeds flowers, placement, wind and sensor noise; the vehicles (their motor
        # variation, hence the calibration) stay those of the scenario
        scn = scn.with_fixed_vehicles()
        self.scenario = scn
        self.max_cycles = int(max_cycles)
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=float(scn.simulation.control_rate_hz))
        # _like: another env of this same scenario (the vectorised env's copies) whose vehicle (read
        # only) and flower count are taken instead of loading and generating them again
        self.vehicle = _like.vehicle if _like is not None else scn.load_vehicle()
        if calibration is not None:
            from ..control.calibration import Calibration
            calibration = calibration if isinstance(calibration, Calibration) else Calibration.load(calibration)
            if calibration.n != scn.swarm.n_vehicles:
                raise ValueError(f"calibration: holds {calibration.n} vehicles, the scenario has {scn.swarm.n_vehicles}")
        self.calibration = calibration if calibration is not None else cached_calibration(scn, self.vehicle)
        n = scn.swarm.n_vehicles
        self.possible_agents = [f"vehicle_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.mode = scn.control.action_mode
        self.layout = Layout(len(scn.flowers.species), scn.env.k_flowers, scn.env.k_vehicles)
        self._action_space = spaces.Box(-1.0, 1.0, (ACTION_DIMS[self.mode],), np.float32)
        self._obs_space = spaces.Box(-np.inf, np.inf, (self.layout.size,), np.float32)
        n_flowers = _like._n_flowers if _like is not None else generate_flowers(scn).n   # the count does not depend on the seed
        self._n_flowers = n_flowers
        self.state_space = spaces.Box(-np.inf, np.inf, (n * (17 + self.layout.n_species) + 2 * n_flowers + 1,), np.float32)
        self._rng = np.random.default_rng(int(scn.simulation.seed))
        self._seed = int(scn.simulation.seed)
        self.stepper: PeriodStepper | None = None
        self._swarm_slot = None   # the vectorised env (envs.vector) sets: () -> its SwarmSlice for this copy
        self._viewer = None
        self.num_cycles = 0

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent):
        """The same Box for every agent (see Layout for the blocks)."""
        return self._obs_space

    def action_space(self, agent):
        """Box [-1, 1]^d, d = 3 (waypoint, wrench) or 4 (drive)."""
        return self._action_space

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**32:
                raise ValueError(f"seed: expected an integer in [0, 2^32), got {seed!r}")
            self._rng = np.random.default_rng(int(seed))
            ep_seed = int(seed)
        elif self.stepper is None:
            ep_seed = self._seed
        else:
            ep_seed = int(self._rng.integers(0, 2**32 - 1))
        scn = self.scenario
        scn = dataclasses.replace(scn, simulation=dataclasses.replace(scn.simulation, seed=ep_seed))
        self.episode_seed = ep_seed
        self.episode_scenario = scn
        st = PeriodStepper(scn, self.vehicle, self.calibration, generate_flowers(scn),
                           duration_s=self.max_cycles * scn.control_dt + 1.0,
                           swarm=self._swarm_slot() if self._swarm_slot is not None else None)
        st.prime()
        self.stepper = st
        if self._viewer is not None:   # the field may differ: a fresh view
            self._viewer.close()
            self._viewer = None
        self.mapper = ActionMapper(self.mode, scn, self.calibration, st.task.rest_height_m)
        self.obs_builder = ObservationBuilder(scn, st.flowers, st.task, self.layout)
        if self._n_flowers != st.flowers.n:
            raise RuntimeError("the flower count changed with the seed")
        if self.mode in ("waypoint", "velocity"):   # on the pad, motors off, until a take-off command arrives
            st.ctl.phase[:] = st.ctl.OFF
        self.agents = list(self.possible_agents)
        self.num_cycles = 0
        self._m = st.measure()
        obs = self._observe()
        infos = {a: {} for a in self.agents}
        if self.render_mode == "human":
            self.render()
        return obs, infos

    def _motors_on(self) -> np.ndarray:
        return motors_on(self.mode, self.stepper.ctl, self.stepper.task)

    def _observe(self) -> dict:
        o = self._observe_rows()
        return {a: o[self._index[a]] for a in self.agents}

    def step(self, actions: dict):
        if self.stepper is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError("the episode is over (no agents left): call reset()")
        st = self.stepper
        if not isinstance(actions, dict):
            raise TypeError(f"actions: expected a dict agent -> action array, got {type(actions).__name__}")
        A = np.zeros((st.n, ACTION_DIMS[self.mode]))
        for a in self.agents:
            if a not in actions:
                raise ValueError(f"actions: no action for live agent {a!r} (every agent in env.agents needs one)")
        for a, act in actions.items():
            i = self._index.get(a)
            if i is None:
                raise ValueError(f"actions: unknown agent {a!r}; agents are {self.possible_agents[0]} ... {self.possible_agents[-1]}")
            if act is None:
                continue
            x = np.asarray(act, dtype=float)
            if x.shape != A.shape[1:] or not np.all(np.isfinite(x)):
                raise ValueError(f"actions[{a!r}]: expected {A.shape[1]} finite numbers in [-1, 1] "
                                 f"({self.mode} mode), got {act!r}")
            A[i] = x
        res = st.advance(*self._commands(A))
        live_before = list(self.agents)
        o, reward, ended, truncated = self._conclude(res)
        rewards = {a: float(reward[self._index[a]]) for a in live_before}
        terminations = {a: bool(ended[self._index[a]]) for a in live_before}
        truncations = {a: truncated and not terminations[a] for a in live_before}
        status = st.task.status
        infos = {a: {"status": Status(int(status[self._index[a]])).name.lower()} for a in live_before}
        self.agents = [a for a in live_before if not (terminations[a] or truncations[a])]
        obs = {a: o[self._index[a]] for a in live_before}
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _commands(self, A: np.ndarray):
        """(V_pp, V_b) of this period for the (N, d) actions A (rows of ended agents ignored)."""
        st = self.stepper
        return self.mapper.commands(A, self._m, st.ctl, st.task.alive.copy(), st.control_dt)

    def _conclude(self, res):
        """After the period: the next measurement and the (N, size) observations, with the period's
        rewards (N,), which vehicles have ended (N,) and whether the episode is truncated."""
        self._close_period(self.stepper.measure())
        return self._observe_rows(), res.reward, ~self.stepper.task.alive, self.num_cycles >= self.max_cycles

    def _close_period(self, m) -> None:
        """The period is over: m is the next measurement (`stepper.measure()`)."""
        self.num_cycles += 1
        self._m = m

    def _observe_args(self) -> tuple:
        """ObservationBuilder.observe's arguments now (after `_close_period`)."""
        st = self.stepper
        return self._m, st.home, self._motors_on(), st.task.alive, self.num_cycles / self.max_cycles

    def _observe_rows(self) -> np.ndarray:
        return self.obs_builder.observe(*self._observe_args())

    def state(self) -> np.ndarray:
        if self.stepper is None:
            raise RuntimeError("call reset() before state()")
        st = self.stepper
        return self.obs_builder.state(st.swarm, st.task.alive, self.num_cycles / self.max_cycles)

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            import gymnasium
            gymnasium.logger.warn("render() called without render_mode (env(render_mode='rgb_array' or 'human'))")
            return None
        if self.stepper is None:
            raise RuntimeError("call reset() before render()")
        st = self.stepper
        if self.render_mode == "rgb_array":
            from ..viz.snapshot import render_rgb
            return render_rgb(self.episode_scenario, st.flowers, st.swarm, st.task)
        from ..viz.live import LiveView
        if self._viewer is None:
            self._viewer = LiveView(self.episode_scenario, st.flowers, st.n)
            print(f"pollination_v0: live view at {self._viewer.url}", file=sys.stderr, flush=True)
        self._viewer.update(st.t, st.swarm, st.task)
        return None

    def close(self):
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
