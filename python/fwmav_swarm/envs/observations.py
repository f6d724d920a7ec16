"""Observation and global-state layout of the pollination environment, built for all agents at once
(docs/env.md, "Observations"). Agents see only their SENSED state (sensing.Measurement: mocap fit,
electronics), the known map (flowers, hives) and the flower states, never the true body state;
`state()` (for centralised critics) is the true state of everything.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..swarm import euler_zyx

RATE_SCALE = 0.1          # [1 / (rad/s)] euler rates are multiplied by this
CURRENT_SCALE = 10.0      # [1 / A] motor currents are multiplied by this


@dataclass(frozen=True)
class Layout:
    """Sizes and slices of one agent's observation vector."""
    n_species: int
    k_flowers: int
    k_vehicles: int

    @property
    def flower_width(self) -> int:
        return 7 + self.n_species         # dx, dy, dz, present, pollinated, pollen left, useful, species one-hot

    @property
    def vehicle_width(self) -> int:
        return 7                          # dx, dy, dz, dvx, dvy, dvz, present

    def blocks(self) -> list[tuple[str, int]]:
        """(name, size) in order."""
        return [("position", 3), ("velocity", 3), ("attitude", 3), ("attitude_rate", 3), ("case_temperature", 2),
                ("current", 2), ("pollen", self.n_species), ("hive", 3), ("motors_on", 1), ("time", 1),
                ("flowers", self.k_flowers * self.flower_width), ("vehicles", self.k_vehicles * self.vehicle_width)]

    @property
    def size(self) -> int:
        return sum(s for _, s in self.blocks())

    def slices(self) -> dict[str, slice]:
        out, i = {}, 0
        for name, s in self.blocks():
            out[name] = slice(i, i + s)
            i += s
        return out


class ObservationBuilder:
    """Builds the (N, size) observation matrix and the global state vector."""

    def __init__(self, scn, flowers, task, layout: Layout):
        self.layout = layout
        X, Y = scn.world.field_size_m
        self.centre = np.array([X / 2, Y / 2])
        self.half = np.array([X / 2, Y / 2])
        self.z_scale = float(scn.env.waypoint_z_m[1])
        self.ambient = float(scn.world.ambient_temperature_c)
        self.t_range = float(task.burnout_case_c) - self.ambient
        self.capacity = max(float(scn.task.vehicle_pollen_capacity), 1e-9)
        self.hives = np.c_[task.hives_xy, np.zeros(len(task.hives_xy))]
        self.task = task
        fl = flowers
        self.flower_capacity = np.maximum(fl.capacity, 1e-9)
        self.flower_order = scn.env.flower_order

    def nearest_hive(self, pos: np.ndarray) -> np.ndarray:
        """(rows, 3) [m] the hive (on the ground) nearest to each position pos (rows, 3) [m]; equal
        distances: the first hive of the scenario."""
        if len(self.hives) == 1:
            return np.broadcast_to(self.hives[0], pos.shape)
        return self.hives[np.argmin(((pos[:, None, :] - self.hives[None]) ** 2).sum(2), axis=1)]

    def observe(self, m, pos_fallback: np.ndarray, motors_on: np.ndarray, alive: np.ndarray, time_frac: float) -> np.ndarray:
        """(N, size) float32 observations from measurement m (before the first valid measurement the
        known start spots `pos_fallback` stand in for the position, zeros for the rest)."""
        return ObservationBuilder.observe_many([self], m, pos_fallback, motors_on, alive, [time_frac])[0]

    @staticmethod
    def observe_many(builders: list, m, pos_fallbacks, motors_on, alive, time_fracs, task=None) -> np.ndarray:
        """(E, N, size) float32: `observe` of each builder of `builders` (copies of one scenario: the
        vectorised env) with its own arguments, every block computed once over all E x N rows: m the
        copies' Measurement stacked over the E x N rows (valid per row, or one flag), pos_fallbacks,
        motors_on, alive (E N, ...) arrays, time_fracs one per copy; task: the copies'
        TaskModel(copies=E) (the flower rows; None: the one builder's own task)."""
        b0 = builders[0]
        task = b0.task if task is None else task
        L, E = b0.layout, len(builders)
        N = len(m.pos) // E
        ok = np.broadcast_to(np.asarray(m.valid, bool).reshape(-1, 1), (E * N, 1))
        pos = np.where(ok, m.pos, np.asarray(pos_fallbacks, float).reshape(E * N, 3))
        vel, eul, rate = (np.where(ok, x, 0.0) for x in (m.vel, m.euler, m.euler_rate))
        motors = np.asarray(motors_on, float).reshape(E * N)
        alive_all = np.asarray(alive, bool).reshape(E, N)
        eul[:, 2] = np.angle(np.exp(1j * eul[:, 2]))      # yaw wrapped to [-pi, pi] (0 stays 0)
        out = np.zeros((E * N, L.size))
        sl = L.slices()
        out[:, sl["position"]] = np.c_[(pos[:, :2] - b0.centre) / b0.half, pos[:, 2] / b0.z_scale]
        out[:, sl["velocity"]] = vel
        out[:, sl["attitude"]] = eul
        out[:, sl["attitude_rate"]] = rate * RATE_SCALE
        out[:, sl["case_temperature"]] = (m.T_case - b0.ambient) / b0.t_range
        out[:, sl["current"]] = m.current * CURRENT_SCALE
        out[:, sl["pollen"]] = task.load / b0.capacity
        out[:, sl["hive"]] = b0.nearest_hive(pos) - pos  # the hives are the scenario's: the same in every copy
        out[:, sl["motors_on"]] = motors[:, None]
        out[:, sl["time"]] = np.repeat(np.asarray(time_fracs, float), N)[:, None]
        if L.k_flowers:
            out[:, sl["flowers"]] = b0._flowers(task, pos).reshape(E * N, -1)
        if L.k_vehicles:
            out[:, sl["vehicles"]] = _vehicle_blocks(L, pos.reshape(E, N, 3), vel.reshape(E, N, 3),
                                                     alive_all).reshape(E * N, -1)
        return out.astype(np.float32).reshape(E, N, L.size)

    def _flowers(self, task, pos: np.ndarray) -> np.ndarray:
        """The flower rows of every vehicle row of `task` (a TaskModel of one or more copies; each
        vehicle sees its own copy's flowers) at positions pos (rows, 3): (rows, k_flowers, flower_width),
        filled in C++ (cpp/include/fwmav/neighbours.hpp; `_flowers_numpy` is its twin)."""
        L = self.layout
        F = task._n_flowers
        if F == 0:
            return np.zeros((len(pos), L.k_flowers, L.flower_width))
        from .. import _engine
        idx = self._nearest_flowers(task, pos)
        return _engine.flower_rows(idx, task._fbase, task.visit_points, pos, task.flower_pollinated, task.flower_pollen,
                                   task.flowers.capacity, task.useful_flowers(idx), task.flowers.species,
                                   L.n_species, L.k_flowers)

    def _nearest_flowers(self, task, pos: np.ndarray) -> np.ndarray:
        """(rows, k) each row's nearest flowers of its copy, k = min(k_flowers, F); in the useful order
        the useful flowers first (nearest first), then the others (nearest first)."""
        k = min(self.layout.k_flowers, task._n_flowers)
        return task.nearest_flowers(pos, k, prefer=task.useful_flowers() if self.flower_order == "useful" else None)

    def _flowers_numpy(self, task, pos: np.ndarray) -> np.ndarray:
        """The NumPy twin of `_flowers` (tests/test_vector_env.py)."""
        L, N = self.layout, len(pos)
        block = np.zeros((N, L.k_flowers, L.flower_width))
        if task._n_flowers == 0:
            return block
        idx = self._nearest_flowers(task, pos)
        k = idx.shape[1]
        _, g = task._own_flowers(idx)
        block[:, :k, 0:3] = task.visit_points[g] - pos[:, None, :]
        block[:, :k, 3] = 1.0
        block[:, :k, 4] = task.flower_pollinated[g]
        block[:, :k, 5] = task.flower_pollen[g] / np.maximum(task.flowers.capacity[g], 1e-9)
        block[:, :k, 6] = task.useful_flowers(idx)
        block[:, :k, 7:] = np.eye(L.n_species)[task.flowers.species[g]]
        return block

    # ------------------------------------------------------------------ global state
    def state_size(self, n: int, n_flowers: int) -> int:
        return n * (17 + self.layout.n_species) + 2 * n_flowers + 1

    def state(self, swarm, alive: np.ndarray, time_frac: float) -> np.ndarray:
        """True state: per vehicle position [m], world velocity [m/s], roll/pitch/yaw [rad], body rates
        x RATE_SCALE, case temperatures (normalised), currents x CURRENT_SCALE, pollen per species /
        capacity, alive; then per flower pollinated and pollen left / capacity; then the time fraction."""
        task = self.task
        veh = np.concatenate([swarm.pos, swarm.vel_world, euler_zyx(swarm.quat), swarm.omega * RATE_SCALE,
                              (swarm.T_case - self.ambient) / self.t_range, swarm.current * CURRENT_SCALE,
                              task.load / self.capacity, alive[:, None].astype(float)], axis=1)
        fl = np.concatenate([task.flower_pollinated.astype(float), task.flower_pollen / self.flower_capacity])
        # a diverged vehicle's engine state may be non-finite: zeros there (its alive flag is 0)
        return np.nan_to_num(np.concatenate([veh.ravel(), fl, [time_frac]]), nan=0.0, posinf=0.0, neginf=0.0).astype(np.float32)


BRUTE_FORCE_MAX_AGENTS = 512   # agents per copy up to which the neighbour rows come from all pairs (C++)


def _vehicle_block_kdtree(L: Layout, pos: np.ndarray, vel: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """`_vehicle_blocks` of one copy, (N, k_vehicles, vehicle_width), by a k-d tree of its live agents."""
    N = len(pos)
    block = np.zeros((N, L.k_vehicles, L.vehicle_width))
    live = np.flatnonzero(alive)
    k = min(L.k_vehicles + 1, live.size)
    if k < 2:
        return block
    _, j = cKDTree(pos[live]).query(pos, k=k)
    j = live[j.reshape(N, k)]
    # drop each agent itself (a dead agent's own row holds only live others)
    not_self = j != np.arange(N)[:, None]
    keep = np.argsort(~not_self, axis=1, kind="stable")[:, :k - 1]
    j = np.take_along_axis(j, keep, 1)
    ok = np.take_along_axis(not_self, keep, 1)
    block[:, :k - 1, 0:3] = np.where(ok[..., None], pos[j] - pos[:, None, :], 0.0)
    block[:, :k - 1, 3:6] = np.where(ok[..., None], vel[j] - vel[:, None, :], 0.0)
    block[:, :k - 1, 6] = ok
    return block


def _vehicle_blocks(L: Layout, pos: np.ndarray, vel: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """(E, N, k_vehicles, vehicle_width): for every agent of each of E copies its k_vehicles nearest
    live other agents of the same copy (nearest first), relative position [m]
    and velocity [m/s] and a present flag (0 rows where there are fewer). A dead agent sees live
    others only: k_e - 1 of them, k_e = min(k_vehicles + 1, live agents of its copy). Up to
    BRUTE_FORCE_MAX_AGENTS agents per copy from all pairs of each copy in C++
    (cpp/include/fwmav/neighbours.hpp; equal distances: lower agent index first), above by a k-d tree
    per copy (its order among equal distances): made per row or per copy, so that a copy's rows are
    the same whatever the other copies hold."""
    E, N = alive.shape
    if N > BRUTE_FORCE_MAX_AGENTS:    # per copy, by a k-d tree (all pairs would cost N^2)
        return np.stack([_vehicle_block_kdtree(L, pos[e], vel[e], alive[e]) for e in range(E)])
    kk = min(L.k_vehicles, N - 1)
    if kk < 1:
        return np.zeros((E, N, L.k_vehicles, L.vehicle_width))
    from .. import _engine
    k_e = np.minimum(L.k_vehicles + 1, alive.sum(1))                    # (E,)
    P, V = pos.reshape(E * N, 3), vel.reshape(E * N, 3)
    start = np.repeat(np.arange(E, dtype=np.int64) * N, N)
    j = _engine.nearest_in_groups(P, P, start, N, self=np.tile(np.arange(N, dtype=np.int64), E),
                                  point_ok=alive.reshape(-1).astype(np.uint8), limit=np.repeat(k_e - 1, N), k=kk)
    block = _engine.neighbour_rows(j, start, P, V, L.k_vehicles)
    return block.reshape(E, N, L.k_vehicles, L.vehicle_width)
