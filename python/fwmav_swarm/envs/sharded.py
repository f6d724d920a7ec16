"""The vectorised pollination env spread over worker processes: `ShardedVecPollinationEnv`
(docs/env.md, "Worker processes").

    from fwmav_swarm.envs.sharded import ShardedVecPollinationEnv
    venv = ShardedVecPollinationEnv("pollination", num_envs=64, workers=2,
                                    overrides={"simulation.fidelity": "averaged"})
    obs, infos = venv.reset(seed=0)             # as VecPollinationEnv: (E, N, obs_size) float32
    obs, rew, term, trunc, infos = venv.step(actions)
    venv.close()

Why: a `VecPollinationEnv` step is one engine call plus Python around it over all E x N agents, and
that Python runs on one core. At averaged fidelity the Python is most of the step, so on a machine with
W cores W processes, each holding a `VecPollinationEnv` of about E / W of the copies, step W shards at
once. The copies are independent (their own seeds, flowers, wind, sensors and task state), so copy e
gives the same numbers bit for bit whichever shard it is in (tests/test_sharded_env.py: against one
VecPollinationEnv of all E copies).

How: the workers are started with the "spawn" method (no fork of a process that may hold threads),
each with one engine thread and `OMP_NUM_THREADS=1` (the W processes are the parallelism); the
actions, observations, rewards, flags and final observations move through shared memory, one small
message per worker and step. The calibration is made (or taken from `calibration`) once in this
process and handed to every worker.

Same interface as VecPollinationEnv for what a trainer uses: `reset`, `step`, `close`, `active`,
`last_infos`, `num_envs`, `n_agents`, `possible_agents`, `mode`, `action_dim`, `obs_size`, the single
spaces, `scenario`, `max_cycles`, `calibration`, `homes`, `waypoint_actions`, `num_cycles`, `state`;
so the adapters `AgentVecEnv`, `GymAgentVectorEnv` (envs.vector) and the RLlib one take it as they
take a VecPollinationEnv. Not here: `engine` and `copies` (they live in the workers).
"""
from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import signal
import time
import traceback
from contextlib import contextmanager

import numpy as np

from .vector import VecPollinationEnv, _seed_list, check_actions


def _shard_bounds(E: int, W: int) -> list[tuple[int, int]]:
    """W consecutive ranges of copies, sizes differing by at most one (the first ones larger)."""
    q, r = divmod(E, W)
    out, a = [], 0
    for w in range(W):
        b = a + q + (w < r)
        out.append((a, b))
        a = b
    return out


def _buffer_layout(E: int, N: int, d: int, obs: int) -> dict:
    """name -> (shape, dtype) of the shared arrays, every one with the copies first."""
    return {"actions": ((E, N, d), np.float64), "obs": ((E, N, obs), np.float32), "rew": ((E, N), np.float64),
            "term": ((E, N), np.bool_), "trunc": ((E, N), np.bool_), "active0": ((E, N), np.bool_),
            "active": ((E, N), np.bool_), "status": ((E, N), np.int8), "reset": ((E,), np.bool_),
            "pollinated": ((E,), np.int64), "episode_seed": ((E,), np.int64), "final": ((E, N, obs), np.float32),
            "has_final": ((E,), np.bool_), "num_cycles": ((E,), np.int64)}


def _views(raw: dict, layout: dict) -> dict:
    return {k: np.frombuffer(raw[k], dtype=dt).reshape(shape) for k, (shape, dt) in layout.items()}


def _worker(conn, lo: int, hi: int, env_kwargs: dict, raw: dict, layout: dict) -> None:
    """One shard: copies lo..hi-1 in a VecPollinationEnv; answers "reset", "step", "call", "close"."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the parent's to handle (it closes the workers)
    try:
        env = VecPollinationEnv(num_envs=hi - lo, **env_kwargs)
        buf = {k: v[lo:hi] for k, v in _views(raw, layout).items()}
    except BaseException as ex:     # noqa: BLE001 - reported to the parent, which raises it
        conn.send(("error", _portable(ex)))
        return
    conn.send(("ok", None))
    step_s = 0.0          # [s] wall time in env.step and the copies into shared memory

    def publish(obs):
        buf["obs"][:] = obs
        buf["active"][:] = env.active
        buf["num_cycles"][:] = env.num_cycles
        buf["episode_seed"][:] = [c.episode_seed for c in env.copies]

    while True:
        try:
            cmd, arg = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        try:
            if cmd == "reset":
                obs, _ = env.reset(seed=arg)
                publish(obs)
                reply = None
            elif cmd == "step":
                t0 = time.perf_counter()
                obs, rew, term, trunc, info = env.step(buf["actions"])
                publish(obs)
                buf["rew"][:], buf["term"][:], buf["trunc"][:] = rew, term, trunc
                buf["active0"][:], buf["status"][:] = info["active"], info["status"]
                buf["reset"][:], buf["pollinated"][:] = info["reset"], info["pollinated"]
                for e, fo in enumerate(info["final_observation"]):
                    buf["has_final"][e] = fo is not None
                    if fo is not None:
                        buf["final"][e] = fo
                step_s += time.perf_counter() - t0
                reply = None
            elif cmd == "call":
                name, args = arg
                reply = getattr(env, name)(*args)
            elif cmd == "get":
                reply = step_s if arg == "step_s" else getattr(env, arg)
            elif cmd == "close":
                env.close()
                conn.send(("ok", None))
                return
            else:
                raise ValueError(f"unknown command {cmd!r}")
        except BaseException as ex:     # noqa: BLE001
            conn.send(("error", _portable(ex)))
            continue
        try:
            conn.send(("ok", reply))
        except Exception as ex:     # noqa: BLE001 - a reply that does not pickle
            conn.send(("error", RuntimeError(f"{cmd} {arg!r}: the worker's reply cannot be sent ({ex})")))


def _portable(ex: BaseException) -> BaseException:
    """ex if it pickles, else a RuntimeError with its text; the worker's traceback appended."""
    import pickle
    tb = "".join(traceback.format_exception(type(ex), ex, ex.__traceback__))
    try:
        pickle.dumps(ex)
        ex.worker_traceback = tb
        return ex
    except Exception:     # noqa: BLE001
        return RuntimeError(f"{type(ex).__name__}: {ex}\n{tb}")


@contextmanager
def _environ(**kv):
    old = {k: os.environ.get(k) for k in kv}
    os.environ.update(kv)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class ShardedVecPollinationEnv:
    """E copies of the pollination environment in `workers` processes (module docstring).

    scenario, num_envs, max_cycles, overrides, calibration, autoreset and further keyword overrides: as
    `VecPollinationEnv`; workers: W processes, 1 <= W <= E (default: the CPUs this process may use,
    at most E). Each worker runs `simulation.threads` = 1."""

    def __init__(self, scenario="pollination", num_envs: int = 1, workers: int | None = None,
                 max_cycles: int | None = None, overrides: dict | None = None, calibration=None,
                 autoreset: bool = True, **more_overrides):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs: expected a positive integer number of copies, got {num_envs!r}")
        E = int(num_envs)
        if workers is None:
            workers = min(E, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= E:
            raise ValueError(f"workers: expected an integer number of processes from 1 to num_envs = {E}, got {workers!r}")
        if not isinstance(autoreset, (bool, np.bool_)):
            raise ValueError(f"autoreset: expected True or False, got {autoreset!r}")
        from .pollination import PollinationEnv
        # one env here for the scenario, the spaces and the calibration (made once, given to every worker)
        first = PollinationEnv(scenario=scenario, max_cycles=max_cycles, overrides=overrides, calibration=calibration,
                               **more_overrides)
        self.scenario = scn = first.scenario
        self.calibration = first.calibration
        self.num_envs, self.workers = E, int(workers)
        self.max_cycles = first.max_cycles
        self.n_agents = N = scn.swarm.n_vehicles
        self.possible_agents = list(first.possible_agents)
        self.mode = first.mode
        self.action_dim = first.action_space(self.possible_agents[0]).shape[0]
        self.single_observation_space = first.observation_space(self.possible_agents[0])
        self.single_action_space = first.action_space(self.possible_agents[0])
        self.obs_size = self.single_observation_space.shape[0]
        first.close()
        self.render_mode = None
        self._layout = _buffer_layout(E, N, self.action_dim, self.obs_size)
        ctx = mp.get_context("spawn")
        self._raw = {k: ctx.RawArray("b", int(np.prod(shape)) * np.dtype(dt).itemsize)
                     for k, (shape, dt) in self._layout.items()}
        self._buf = _views(self._raw, self._layout)
        one_thread = dataclasses.replace(scn, simulation=dataclasses.replace(scn.simulation, threads=1))
        env_kwargs = dict(scenario=one_thread, max_cycles=self.max_cycles, calibration=self.calibration,
                          autoreset=bool(autoreset))
        self._bounds = _shard_bounds(E, self.workers)
        self._conns, self._procs = [], []
        try:
            with _environ(OMP_NUM_THREADS="1"):
                for lo, hi in self._bounds:
                    parent, child = ctx.Pipe()
                    p = ctx.Process(target=_worker, args=(child, lo, hi, env_kwargs, self._raw, self._layout),
                                    daemon=True, name=f"fwmav-shard-{lo}-{hi - 1}")
                    p.start()
                    child.close()
                    self._conns.append(parent)
                    self._procs.append(p)
            self._gather()
        except BaseException:
            self.close()
            raise
        self.active = np.zeros((E, N), bool)
        self.last_infos = None
        self._started = False

    # ------------------------------------------------------------------ messages
    def _gather(self) -> list:
        """Every worker's reply to the message just sent; a worker's error raised here (naming it)."""
        out, err = [], None
        for w, c in enumerate(self._conns):
            try:
                kind, val = c.recv()
            except EOFError:
                lo, hi = self._bounds[w]
                kind, val = "error", RuntimeError(f"worker {w} (copies {lo}..{hi - 1}) exited unexpectedly "
                                                  f"(exit code {self._procs[w].exitcode})")
            if kind == "error" and err is None:
                err = val
            out.append(val)
        if err is not None:
            raise err
        return out

    def _send_all(self, cmd: str, args: list) -> list:
        if not self._conns:
            raise RuntimeError("ShardedVecPollinationEnv: the env is closed")
        for c, a in zip(self._conns, args):
            c.send((cmd, a))
        return self._gather()

    def _call(self, name: str, *per_worker_args) -> list:
        """Each worker's `VecPollinationEnv.name(*args)`; per_worker_args: one tuple per worker."""
        args = per_worker_args[0] if per_worker_args else [()] * self.workers
        return self._send_all("call", [(name, tuple(a)) for a in args])

    # ------------------------------------------------------------------ episodes
    def reset(self, seed=None, options=None):
        """As VecPollinationEnv.reset: seed None (each copy's next seed; at the first reset
        simulation.seed + e), an int s (copy e gets s + e) or a list of E seeds."""
        if seed is None and not self._started:
            seed = int(self.scenario.simulation.seed)
        seeds = None if seed is None else _seed_list(seed, self.num_envs)
        self._send_all("reset", [None if seeds is None else seeds[lo:hi] for lo, hi in self._bounds])
        self._started = True
        self.active[:] = self._buf["active"]
        return self._buf["obs"].copy(), {"seed": self._buf["episode_seed"].copy()}

    def step(self, actions):
        """As VecPollinationEnv.step (the same arrays and infos)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        self._buf["actions"][:] = check_actions(actions, self.active, self.possible_agents, self.action_dim, self.mode)
        self._send_all("step", [None] * self.workers)
        b = self._buf
        self.active[:] = b["active"]
        final = [b["final"][e].copy() if b["has_final"][e] else None for e in range(self.num_envs)]
        infos = {"status": b["status"].copy(), "reset": b["reset"].copy(), "active": b["active0"].copy(),
                 "pollinated": b["pollinated"].copy(), "final_observation": final,
                 "episode_seed": b["episode_seed"].copy()}
        self.last_infos = infos
        return b["obs"].copy(), b["rew"].copy(), b["term"].copy(), b["trunc"].copy(), infos

    # ------------------------------------------------------------------ what the workers hold
    @property
    def num_cycles(self) -> np.ndarray:
        """(E,) control periods each copy has run in its episode."""
        return self._buf["num_cycles"].copy()

    @property
    def homes(self) -> np.ndarray:
        """(E, N, 3) [m] each agent's start spot this episode."""
        return np.concatenate(self._send_all("get", ["homes"] * self.workers))

    def waypoint_actions(self, targets_m) -> np.ndarray:
        """As VecPollinationEnv.waypoint_actions."""
        t = np.asarray(targets_m, float)
        if t.shape != (self.num_envs, self.n_agents, 3):
            raise ValueError(f"targets_m: expected shape ({self.num_envs}, {self.n_agents}, 3) [m], got {t.shape}")
        return np.concatenate(self._call("waypoint_actions", [(t[lo:hi],) for lo, hi in self._bounds]))

    def state(self) -> np.ndarray:
        """(E, state_size) true global states."""
        return np.concatenate(self._call("state"))

    @property
    def engine_s(self) -> float:
        """[s] the largest of the workers' wall time inside their engine calls (the shards run at once)."""
        return max(self._send_all("get", ["engine_s"] * self.workers))

    @property
    def worker_step_s(self) -> list[float]:
        """[s] each worker's wall time inside its steps (VecPollinationEnv.step and the copies into shared
        memory); the rest of this env's step time is the messages and waiting for the slowest shard."""
        return self._send_all("get", ["step_s"] * self.workers)

    @property
    def engine_calls(self) -> int:
        return max(self._send_all("get", ["engine_calls"] * self.workers))

    def close(self) -> None:
        """Stops the workers (idempotent)."""
        for c in self._conns:
            try:
                c.send(("close", None))
            except (BrokenPipeError, OSError):
                pass
        for c in self._conns:
            try:
                if c.poll(30):
                    c.recv()
            except (EOFError, OSError):
                pass
            c.close()
        for p in self._procs:
            p.join(timeout=10)
            if p.is_alive():
                p.terminate()
                p.join(timeout=5)
        self._conns, self._procs = [], []

    def __del__(self):
        try:
            self.close()
        except Exception:     # noqa: BLE001 - interpreter shutdown
            pass
