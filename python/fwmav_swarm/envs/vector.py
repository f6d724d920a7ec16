"""Many pollination swarms in one engine: `VecPollinationEnv` (docs/env.md, "Vectorised environment").

    from fwmav_swarm.envs.vector import VecPollinationEnv
    venv = VecPollinationEnv("hover", num_envs=8, max_cycles=230, overrides={"swarm.n_vehicles": 4})
    obs, infos = venv.reset(seed=[0, 1, 2, 3, 4, 5, 6, 7])    # obs (E, N, obs_size) float32
    obs, rew, term, trunc, infos = venv.step(actions)            # actions (E, N, action_dim) in [-1, 1]

E independent copies of the scenario (each with its own seed: flowers, placement, wind, sensor noise
and task state) whose E x N vehicles are advanced in ONE engine call per step (`Swarm.step_sampled`
over all of them; the snapshots every copy needs for its motion-capture frames are the union of
theirs). Each copy is a `PollinationEnv` whose `PeriodStepper` works on its rows of the shared engine
(`SwarmSlice`); around the engine call the Python runs once over all E x N agents: one `Controller`
and `ActionMapper` (each copy's controller a view of its rows), one `SensorBank` holding every copy's
motion capture as arrays over copies (its frames, noise generator and fit; the frame schedules are
arrays too), one `TaskModel(copies=E)` (each copy's task model a view) and
`ObservationBuilder.observe_many` over the stacked measurement. Every one of them computes for a copy
exactly what it computes for that copy alone, so a copy equals a separate PettingZoo env with the
same seed and actions (tests/test_vector_env.py: bitwise). The copies' wind is one
`WindField.at_many`; left once per copy: the episode bookkeeping.

Arrays are (E, N, ...): rewards, terminations and truncations are those of the agents that acted this
step (`active`, (E, N) bool, before the step); an agent that has ended gets reward 0 and its actions
are ignored until its copy resets. A copy whose agents have all ended is reset at once (same-step
autoreset): `obs[e]` is then the first observation of its next episode, and
`infos["final_observation"][e]` the last one of the episode that ended (`infos["reset"][e]` True;
`infos["pollinated"][e]`: flowers the copy pollinated in this step);
the other copies carry on. The next episode's seed is drawn from the copy's own generator, as
`PollinationEnv.reset()` without a seed does.

Adapters that treat every agent of every copy as one sub-environment sharing one policy:
`AgentVecEnv` (stable-baselines3 `VecEnv`) and `GymAgentVectorEnv` (`gymnasium.vector.VectorEnv`).
"""
from __future__ import annotations

import time

import numpy as np

from ..control.pid import Controller
from ..control.sensing import Measurement
from ..control.sensor_bank import SensorBank
from ..pollination.scenario import controller_config
from ..pollination.task import FlowerField, TaskModel
from ..pollination.wind import WindField
from ..swarm_slice import SwarmSlice
from .actions import ACTION_DIMS, ActionMapper
from .observations import ObservationBuilder
from .pollination import PollinationEnv, motors_on


def _seed_list(seed, E: int, name: str = "seed") -> list:
    if seed is None:
        return [None] * E
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        return [int(seed) + e for e in range(E)]
    seeds = list(seed)
    if len(seeds) != E:
        raise ValueError(f"{name}: expected an integer or a list of {E} seeds (one per copy), got {len(seeds)}")
    return seeds


def check_actions(actions, active: np.ndarray, possible_agents: list, d: int, mode: str) -> np.ndarray:
    """actions (E, N, d) as floats, validated: the shape, and finite numbers for every active agent (active
    (E, N) bool); the inactive agents' rows zeroed. Errors name the copy and the agent."""
    E, N = active.shape
    try:
        A = np.asarray(actions, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"actions: expected a numeric array of shape ({E}, {N}, {d}), got {type(actions).__name__}") from None
    if A.shape != (E, N, d):
        raise ValueError(f"actions: expected shape ({E}, {N}, {d}) (copies, agents, {mode} action), got {A.shape}")
    bad = active & ~np.all(np.isfinite(A), axis=2)
    if bad.any():
        e, i = map(int, np.argwhere(bad)[0])
        raise ValueError(f"actions[{e}, {i}] (copy {e}, agent {possible_agents[i]!r}): expected {d} finite "
                         f"numbers in [-1, 1] ({mode} mode), got {A[e, i].tolist()}"
                         + (f" ({int(bad.sum())} such rows)" if bad.sum() > 1 else ""))
    return np.where(active[..., None], A, 0.0)


class VecPollinationEnv:
    """E copies of the pollination environment in one engine (module docstring).

    scenario, max_cycles, overrides, calibration and further keyword overrides: as
    `pollination_v0.parallel_env`; num_envs: E >= 1. autoreset False: a copy whose agents have all
    ended is not reset but waits, its agents inactive, until `reset()` (the RLlib adapter's episodes:
    envs.rllib_vector)."""

    def __init__(self, scenario="pollination", num_envs: int = 1, max_cycles: int | None = None,
                 overrides: dict | None = None, calibration=None, autoreset: bool = True, **more_overrides):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs: expected a positive integer number of copies, got {num_envs!r}")
        if not isinstance(autoreset, (bool, np.bool_)):
            raise ValueError(f"autoreset: expected True or False, got {autoreset!r}")
        self.autoreset = bool(autoreset)
        E = int(num_envs)
        first = PollinationEnv(scenario=scenario, max_cycles=max_cycles, overrides=overrides, calibration=calibration,
                               **more_overrides)
        scn = first.scenario
        self.copies = [first] + [PollinationEnv(scenario=scn, max_cycles=first.max_cycles, calibration=first.calibration,
                                                _like=first) for _ in range(E - 1)]
        self.num_envs = E
        self.scenario = scn
        self.max_cycles = first.max_cycles
        self.n_agents = N = scn.swarm.n_vehicles
        self.possible_agents = list(first.possible_agents)
        self.mode = first.mode
        self.action_dim = ACTION_DIMS[self.mode]
        self.single_observation_space = first.observation_space(self.possible_agents[0])
        self.single_action_space = first.action_space(self.possible_agents[0])
        self.obs_size = self.single_observation_space.shape[0]
        self.engine = self._build_engine(scn, first.vehicle, first.calibration, E, N)
        self.slices = [SwarmSlice(self.engine, e * N, N) for e in range(E)]
        self._everyone = SwarmSlice(self.engine, 0, E * N)   # writes every copy's rows in place
        for e, c in enumerate(self.copies):
            c._swarm_slot = (lambda sl=self.slices[e]: sl)
        # one controller and one action mapper over all E x N agents (each copy's controller is a view of
        # its rows: PollinationEnv reads it, this env updates it); the calibration is the copies' N
        # vehicles E times, inverted with a per-copy early exit (Calibration.invert's group_size)
        self.calib_all = first.calibration.subset(np.tile(np.arange(N), E))
        gains, mocap, imu = controller_config(scn)
        self.ctl = Controller(self.calib_all, gains, group_size=N)
        # every copy's motion capture in one bank (each copy's Sensors moves in at its reset) and the
        # copies' frame clocks as arrays: PeriodStepper.begin's schedule, computed for all at once
        self.sensors = SensorBank(E, N, mocap, imu)
        self.k_sub = np.zeros(E, np.int64)        # substeps each copy has done this episode
        self.next_frame = np.zeros(E)             # [s] each copy's next mocap frame time
        R = E * N                                 # the copies' latest measurements, stacked over E x N rows
        self._m_all = Measurement(t=np.zeros(R), frame_time=np.zeros(R), pos=np.zeros((R, 3)), vel=np.zeros((R, 3)),
                                  euler=np.zeros((R, 3)), euler_rate=np.zeros((R, 3)), T_case=np.zeros((R, 2)),
                                  current=np.zeros((R, 2)), valid=np.zeros(R, bool))
        self._homes = np.zeros((E * N, 3))        # [m] each agent's start spot (the observations' stand-in position)
        self.mapper = None      # built at the first reset (it needs the task model's resting height)
        # one task model over all copies (TaskModel(copies=E)); each copy's is a view of its rows
        self.task = None        # built at the first reset
        self.active = np.zeros((E, N), bool)
        self.render_mode = None
        self.engine_s = 0.0
        self.engine_calls = 0
        self._started = False

    @staticmethod
    def _build_engine(scn, vehicle, calib, E: int, N: int):
        """One Swarm of E x N vehicles: E times the scenario's N vehicles (their motor variation drawn as
        `build_swarm` draws it, so each copy has the vehicles a separate env has)."""
        from ..pollination.task import build_swarm
        from ..swarm import Swarm
        if scn.simulation.fidelity == "averaged":
            from ..averaged import averaged_swarm
            return averaged_swarm(scn, vehicle, calib, reps=E)
        one = build_swarm(scn, vehicle, threads=1)
        params = [one.params(i) for i in range(N)] * E
        return Swarm([vehicle] * (E * N), mode="free", dt=scn.dt, threads=scn.simulation.threads, params=params)

    # ------------------------------------------------------------------ episodes
    def reset(self, seed=None, options=None):
        """Resets every copy: seed None (each copy's next seed; at the first reset simulation.seed + e),
        an int s (copy e gets s + e) or a list of E seeds. Returns obs (E, N, obs_size) float32 and infos {"seed": (E,) episode seeds}."""
        if seed is None and not self._started:   # the first episode: simulation.seed + e (not E equal copies)
            seed = int(self.scenario.simulation.seed)
        seeds = _seed_list(seed, self.num_envs)
        obs = np.zeros((self.num_envs, self.n_agents, self.obs_size), np.float32)
        for e, c in enumerate(self.copies):
            obs[e] = self._reset_copy(e, seeds[e])
        self.active[:] = True
        self._started = True
        return obs, {"seed": np.array([c.episode_seed for c in self.copies], np.int64)}

    def _reset_copy(self, e: int, seed) -> np.ndarray:
        """Resets copy e (seed None: its own next seed); its controller's state moves into the shared
        controller's rows, which the copy then sees through a view. Returns its (N, obs_size) observations."""
        c, N = self.copies[e], self.n_agents
        o, _ = c.reset(seed=seed)
        st = c.stepper
        if self.mapper is None:
            self.mapper = ActionMapper(self.mode, self.scenario, self.calib_all, st.task.rest_height_m)
        self.ctl.load(e * N, st.ctl)
        st.ctl = self.ctl.view(e * N, (e + 1) * N)
        if self.task is None:   # the flowers of each copy are put in at its reset
            self.task = TaskModel.from_scenario(self.scenario, FlowerField.concat([st.flowers] * self.num_envs),
                                                c.vehicle, copies=self.num_envs)
        self.task.load_copy(e, st.task)
        st.task = c.obs_builder.task = self.task.view(e, st.flowers)
        # its sensing and frame clock move into the bank and the clock arrays (the stepper keeps the
        # clock's values, written back after every step; its Sensors is retired)
        self.sensors.load_copy(e, st.sensors)
        st.sensors = None
        self.k_sub[e], self.next_frame[e] = st.k_sub, st.next_frame
        self._homes[e * N:(e + 1) * N] = st.home
        m, rows = c._m, slice(e * N, (e + 1) * N)     # its first measurement into the stacked rows
        for k in ("pos", "vel", "euler", "euler_rate", "T_case", "current"):
            getattr(self._m_all, k)[rows] = getattr(m, k)
        self._m_all.t[rows], self._m_all.frame_time[rows], self._m_all.valid[rows] = m.t, m.frame_time, m.valid
        return np.stack([o[a] for a in self.possible_agents])

    def step(self, actions):
        """One control period of every copy; actions (E, N, d). Returns obs (E, N, obs_size) float32,
        rewards (E, N), terminations (E, N), truncations (E, N), infos (dict of (E, ...) arrays)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        A = check_actions(actions, self.active, self.possible_agents, self.action_dim, self.mode)
        E, N = self.num_envs, self.n_agents
        alive = self.task.alive
        st0 = self.copies[0].stepper
        vpp, vb = self.mapper.commands(A.reshape(E * N, -1), self._m_all, self.ctl, alive, st0.control_dt)
        self._everyone.set_drive(vpp=vpp, vb=vb)
        eng = self.engine
        eng._push_drive()
        eng.reset_accumulators()
        substeps = st0.substeps
        p_start = eng.pos.copy()
        offsets = self._frame_schedule(substeps, st0.dt, st0.frame_dt)
        at = np.unique(offsets[offsets > 0])
        te = time.perf_counter()
        snaps = eng.step_sampled(substeps, at)
        self.engine_s += time.perf_counter() - te
        self.engine_calls += 1
        active0 = self.active.copy()
        self._take_frames(snaps, at, offsets)
        self.k_sub += substeps
        for c, k_sub, nf in zip(self.copies, self.k_sub.tolist(), self.next_frame.tolist()):
            st = c.stepper     # the copies' clocks, as PeriodStepper.finish leaves them
            st.k_sub, st.next_frame, st.k = k_sub, nf, st.k + 1
        cdt = st0.control_dt
        res = self.task.step(eng.pos, (eng.pos - p_start) / cdt, eng.T_case, eng.events, cdt,
                             self._everyone.means()["p_elec"])
        npol = np.bincount(self.task._fcopy[res.pollinated], minlength=E)
        self._m_all, per_copy = self._measure()
        for c, m in zip(self.copies, per_copy):
            c._close_period(m)
        obs = self._observe()
        # the agents that acted this step get their rewards, terminations and truncations
        ended = ~self.task.alive.reshape(E, N)
        truncated = np.array([c.num_cycles >= c.max_cycles for c in self.copies])[:, None]
        rew = np.where(active0, res.reward.reshape(E, N), 0.0)
        term = active0 & ended
        trunc = active0 & ~ended & truncated
        status = self.task.status.reshape(E, N).copy()
        live = active0 & ~term & ~trunc
        self.active[:] = live
        reset = np.zeros(E, bool)
        final = [None] * E
        for e in np.flatnonzero((live != active0).any(1) | ~live.any(1)):
            c = self.copies[e]
            c.agents = [a for a, ok in zip(self.possible_agents, live[e]) if ok]
            if live[e].any():
                continue
            if active0[e].any():
                final[e] = obs[e].copy()
            if self.autoreset:
                reset[e] = True
                obs[e] = self._reset_copy(e, None)
                self.active[e] = True
        infos = {"status": status, "reset": reset, "active": active0, "pollinated": npol,
                 "final_observation": final, "episode_seed": np.array([c.episode_seed for c in self.copies], np.int64)}
        self.last_infos = infos
        return obs, rew, term, trunc, infos

    @property
    def calibration(self):
        """The copies' calibration (pollination.stepper; one for all copies: the same vehicles)."""
        return self.copies[0].calibration

    @property
    def homes(self) -> np.ndarray:
        """(E, N, 3) [m] each agent's start spot this episode."""
        return self._homes.reshape(self.num_envs, self.n_agents, 3).copy()

    @property
    def num_cycles(self) -> np.ndarray:
        """(E,) control periods each copy has run in its episode."""
        return np.array([c.num_cycles for c in self.copies], np.int64)

    def waypoint_actions(self, targets_m) -> np.ndarray:
        """(E, N, 3) the waypoint-mode actions whose targets are targets_m (E, N, 3) [m] (world frame;
        clipped to the waypoint box, scenario env.waypoint_z_m and the field). After reset()."""
        if self.mode != "waypoint":
            raise ValueError(f"waypoint_actions: the env is in {self.mode} mode (control.action_mode), not waypoint")
        if self.mapper is None:
            raise RuntimeError("call reset() before waypoint_actions()")
        t = np.asarray(targets_m, float)
        if t.shape != (self.num_envs, self.n_agents, 3):
            raise ValueError(f"targets_m: expected shape ({self.num_envs}, {self.n_agents}, 3) [m], got {t.shape}")
        m = self.mapper
        return np.clip(2.0 * (t - m.lo) / (m.hi - m.lo) - 1.0, -1.0, 1.0)

    def _observe(self) -> np.ndarray:
        """(E, N, obs_size) the copies' observations now, in one `ObservationBuilder.observe_many` over
        the stacked measurement (as each copy's `_observe_args` would give them)."""
        motors = motors_on(self.mode, self.ctl, self.task)    # every copy's at once
        fracs = np.array([c.num_cycles / c.max_cycles for c in self.copies])
        return ObservationBuilder.observe_many([c.obs_builder for c in self.copies], self._m_all, self._homes, motors,
                                               self.task.alive, fracs, task=self.task)

    def _measure(self) -> tuple:
        """PeriodStepper.measure of every copy: the wind of the coming period set in one call, the
        measurements read from the bank in one batch. Returns them stacked over all E x N agents and
        one Measurement per copy (views of the stacked rows)."""
        sts = [c.stepper for c in self.copies]
        self._everyone.set_wind(WindField.at_many([st.wind for st in sts], [st.swarm.pos for st in sts], [st.t for st in sts]))
        return self.sensors.read(self.k_sub * sts[0].dt)

    def _frame_schedule(self, substeps: int, dt: float, frame_dt: float) -> np.ndarray:
        """PeriodStepper.begin's mocap schedule for every copy at once: takes the frames due now (the
        state before the engine call) and returns (E, F) substep offsets (1..substeps-1) of the frames
        inside the period, each copy's in time order, 0 where a copy has fewer than F."""
        eng, E, N = self.engine, self.num_envs, self.n_agents
        k0 = self.k_sub
        end = k0 + substeps
        due = k0 * dt >= self.next_frame - 1e-12        # due now: the state before the call
        if due.any():
            self.sensors.sample_frames(eng.time.reshape(E, N).max(1)[None], due[None], eng.pos[None], eng.quat[None],
                                       eng.omega[None], eng.T_case[None], eng.current[None])
            self.next_frame[due] += frame_dt
        cols = []
        going = np.ones(E, bool)
        while True:
            kf = np.maximum(k0 + 1, np.ceil(self.next_frame / dt - 1e-9).astype(np.int64))
            going &= kf < end                           # due at the period's end: taken at the next start
            if not going.any():
                break
            cols.append(np.where(going, kf - k0, 0))
            self.next_frame[going] += frame_dt
        return np.stack(cols, 1) if cols else np.zeros((E, 0), np.int64)

    def _take_frames(self, snaps, at: np.ndarray, offsets: np.ndarray) -> None:
        """Every copy's mocap frames of this period from the engine call's snapshots (at: their substep
        offsets; offsets: each copy's frames, as `_frame_schedule` returns them), in one
        `SensorBank.sample_frames` whether or not the copies are in step."""
        if not len(at):
            return
        E, N = self.num_envs, self.n_agents
        take = np.zeros((len(at), E), bool)
        e_idx, f_idx = np.nonzero(offsets)
        take[np.searchsorted(at, offsets[e_idx, f_idx]), e_idx] = True
        self.sensors.sample_frames(snaps.time.reshape(len(at), E, N).max(2), take, snaps.pos, snaps.quat,
                                   snaps.omega, snaps.T_case, snaps.current)

    def state(self) -> np.ndarray:
        """(E, state_size) true global states (PollinationEnv.state of each copy)."""
        return np.stack([c.state() for c in self.copies])

    def close(self) -> None:
        for c in self.copies:
            c.close()


# ---------------------------------------------------------------------------------------------------- adapters
class _AgentView:
    """Every agent of every copy as one sub-environment (index e * N + i), sharing one policy.

    A sub-environment is done when its agent terminates or is truncated, or when its copy resets
    while the agent had already ended ("dead padding": from an agent's end until its copy's episode is
    over, its sub-environment returns the copy's observation row for that agent, reward 0, and
    `infos["padding"]` True; the step at which the copy resets closes that padding with done True)."""

    def __init__(self, venv: VecPollinationEnv):
        self.venv = venv
        self.E, self.N = venv.num_envs, venv.n_agents
        self.num_envs = self.E * self.N

    def flat(self, x):
        return np.asarray(x).reshape(self.num_envs, *np.asarray(x).shape[2:])

    def step_flat(self, actions):
        v = self.venv
        A = np.asarray(actions, dtype=float)
        if A.shape != (self.num_envs, v.action_dim):
            raise ValueError(f"actions: expected shape ({self.num_envs}, {v.action_dim}) (copies x agents, "
                             f"{v.mode} action), got {A.shape}")
        obs, rew, term, trunc, info = v.step(A.reshape(self.E, self.N, v.action_dim))
        active = info["active"]
        padding = ~active
        closed = padding & info["reset"][:, None]                  # padding ends with the copy's episode
        term_f = term.reshape(-1)
        trunc_f = (trunc | closed).reshape(-1)
        final = np.zeros_like(obs)
        for e, fo in enumerate(info["final_observation"]):
            if fo is not None:
                final[e] = fo
        return (self.flat(obs), self.flat(rew).astype(np.float32), term_f, trunc_f, padding.reshape(-1),
                info["reset"], final.reshape(self.num_envs, -1))


try:
    from stable_baselines3.common.vec_env import VecEnv as _SB3VecEnv
except ImportError:     # stable-baselines3 is optional
    _SB3VecEnv = object


class AgentVecEnv(_SB3VecEnv):
    """stable-baselines3 `VecEnv` over a VecPollinationEnv: E x N sub-environments (one per agent of
    each copy), observations (E N, obs_size), actions (E N, d). On done, `infos[k]["terminal_observation"]`
    holds the agent's last observation and `infos[k]["TimeLimit.truncated"]` whether it was truncated
    (SB3 bootstraps those); `infos[k]["padding"]` marks dead-padding steps (see _AgentView)."""

    def __init__(self, venv: VecPollinationEnv, seed=None):
        if _SB3VecEnv is object:
            raise ImportError("AgentVecEnv needs stable-baselines3 (pip install stable-baselines3)")
        self.view = _AgentView(venv)
        self.venv = venv
        super().__init__(self.view.num_envs, venv.single_observation_space, venv.single_action_space)
        self._seed = seed
        self._actions = None

    def reset(self):
        seed, self._seed = self._seed, None       # a seed given at construction or by seed() applies once
        obs, _ = self.venv.reset(seed=seed)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self.view.flat(obs)

    def seed(self, seed=None):
        self._seed = seed
        return [seed] * self.num_envs

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, padding, reset, final = self.view.step_flat(self._actions)
        done = term | trunc
        # terminal observations: an agent that ended this step while its copy goes on keeps its own row
        copy_reset = np.repeat(reset, self.view.N)
        infos = []
        for k in range(self.num_envs):
            d = {"padding": bool(padding[k])}
            if done[k]:
                d["terminal_observation"] = final[k] if copy_reset[k] else obs[k]
                d["TimeLimit.truncated"] = bool(trunc[k] and not term[k])
            infos.append(d)
        return obs, rew, done, infos

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name)] * len(self._idx(indices))

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        r = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [r] * len(self._idx(indices))

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._idx(indices))

    def _idx(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else list(indices)


import gymnasium as _gym  # noqa: E402
from gymnasium.vector import AutoresetMode as _AutoresetMode  # noqa: E402
from gymnasium.vector.utils import batch_space as _batch_space  # noqa: E402


class GymAgentVectorEnv(_gym.vector.VectorEnv):
    """`gymnasium.vector.VectorEnv` over a VecPollinationEnv: E x N sub-environments (one per agent of
    each copy), same-step autoreset (Gymnasium's AutoresetMode.SAME_STEP: on done, `infos["final_obs"]`
    and the mask `infos["_final_obs"]`); `infos["padding"]` marks dead-padding steps (see _AgentView)."""

    metadata = {"autoreset_mode": _AutoresetMode.SAME_STEP}

    def __init__(self, venv: VecPollinationEnv):
        self.view = _AgentView(venv)
        self.venv = venv
        self.num_envs = self.view.num_envs
        self.single_observation_space = venv.single_observation_space
        self.single_action_space = venv.single_action_space
        self.observation_space = _batch_space(self.single_observation_space, self.num_envs)
        self.action_space = _batch_space(self.single_action_space, self.num_envs)

    def reset(self, *, seed=None, options=None):
        obs, info = self.venv.reset(seed=seed)
        return self.view.flat(obs), {}

    def step(self, actions):
        obs, rew, term, trunc, padding, reset, final = self.view.step_flat(actions)
        done = term | trunc
        copy_reset = np.repeat(reset, self.view.N)
        fin = np.where(copy_reset[:, None], final, obs)
        infos = {"padding": padding, "_padding": np.ones(self.num_envs, bool)}
        if done.any():
            infos["final_obs"] = np.where(done[:, None], fin, 0.0).astype(np.float32)
            infos["_final_obs"] = done
        return obs, rew, term, trunc, infos

    def close_extras(self, **kwargs):
        self.venv.close()
