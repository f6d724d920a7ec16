"""The baseline policy of `fwmav-swarm run`: a scripted, thermal-aware flower allocator on top of the
per-agent PID stack (`control.Controller`), vectorised over agents.

Every control period `BaselineAllocator.update(measurement, t)` moves each agent's set point
(`Controller.setpoint`, with its velocity `Controller.sp_vel`) along a short path and switches the
agent between phases:

    PAD ──(both cases < resume_case_c)──► OUT (climb to cruise, fly over the flower, descend)
     ▲                                     │ arrived (sensed position)
     │                                     ▼
    LAND ◄── RETURN ◄──(case ≥ return_case_c, or nothing left)── DWELL ──(visit registered)──► OUT (next flower)

- Targets: an agent carrying pollen of a species goes to the nearest unclaimed, unpollinated flower
  of that species (not the one the pollen came from): cross-pollination. An agent without pollen
  goes to the nearest unclaimed, unpollinated flower that still has pollen to give. Claims keep two
  agents off the same flower; a flower an agent failed to visit in time is avoided by that agent
  for `retry_s`.
- Paths: from the pad (and for hops longer than `hop_direct_m`) climb to the cruise height (agents
  are spread over `layers` height layers `layer_step_m` apart, so transits cross each other with
  vertical separation), fly level over the target at the cruise speed, descend to
  flower height + `task.hover_height_m`; short hops between flowers go straight.
- Dwell: the set point holds at the flower until the task model registers the visit (the agent's
  "pollen sensor"), at most `dwell_timeout_s` beyond the flower's dwell time.
- Thermal: each agent tracks how fast its hotter sensed motor case heats (a first-order filter of
  the sensed rate, `rate_tau_s`) and how long the flight home would take from where it is (climb,
  transit at the cruise speed, descent, plus `home_margin_s`). When the case, extrapolated over
  that flight at that rate, would pass `return_case_c`, the agent gives up its flower, flies
  home to its own spot on the hive pad, descends at `land_speed_mps` and cuts its motors at the
  sensed height `touchdown_z_m` (the feet are 0.153 m below the CoM); on the pad the engine's
  thermal model keeps running, and the agent takes off again when both sensed cases are below
  `resume_case_c`. With `cool_in_field` the agent instead lands where it is, on the ground beside
  the flowers (a spot at least `field_clearance_m` from every flower and every other agent's spot),
  cools there and flies on from there: no transit to the hive and back per cooling cycle; with
  nothing to do it lands where it is too and waits there.
- A flight to land waits at each waypoint for the sensed position to come within
  `leg_tolerance_m`, but only until its set point's time along the path plus `home_margin_s`;
  after that it goes on to the descent regardless. A vehicle held off its set point by a steady
  offset (wind against the clamped integrators, weaker hot motors) hovered there before, heating,
  until its motors burnt out: 2 vehicles in `scenarios/pollination.yaml`, seed 1, at the
  0.29985 ms substep, 7-9 s after passing return_case_c.

Control decisions use only the controller's `sensing.Measurement` (sensed position, case
temperatures), the agent's own pollen load and the task's visit notification; per-event work
(picking a target) loops over the few agents that need one, never over all agents per step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.pid import Controller
from .scenario import Scenario
from ..control.sensing import Measurement
from .task import FlowerField, TaskModel


@dataclass
class AllocatorParams:
    return_case_c: float = 65.0      # [°C] be home before the hotter sensed case reaches this
    home_margin_s: float = 3.0       # [s] added to the estimated flight home
    cool_in_field: bool = False      # land to cool on the ground where the agent is, not on the hive
    field_clearance_m: float = 0.3   # [m] a field landing spot's distance from flowers and other spots
    rate_tau_s: float = 2.0          # [s] time constant of the filtered case heating rate
    resume_case_c: float = 40.0      # [°C] take off again when both sensed cases are below this
    cruise_height_m: float = 1.0     # [m] transit height (lowest layer)
    cruise_speed_mps: float = 0.4    # [m/s] speed of the set point along a transit
    climb_speed_mps: float = 0.3     # [m/s] speed of the set point climbing / descending to a flower
    land_speed_mps: float = 0.15     # [m/s] final descent onto the pad
    touchdown_z_m: float = 0.17      # [m] sensed CoM height at which the motors stop
    land_start_z_m: float = 0.4      # [m] height above the pad spot where the final descent begins
    hover_height_m: float = 0.2      # [m] CoM above the flower top (task.hover_height_m)
    layers: int = 3                  # transit height layers
    layer_step_m: float = 0.25       # [m] between layers
    hop_direct_m: float = 1.2        # [m] hops between flowers shorter than this go straight
    leg_tolerance_m: float = 0.12    # [m] sensed distance to an intermediate waypoint to go on
    arrive_tolerance_m: float = 0.08  # [m] sensed distance to the flower point that ends the approach
    dwell_timeout_s: float = 8.0     # [s] beyond the flower's dwell_s before giving the flower up
    transit_timeout_s: float = 15.0  # [s] beyond the nominal transit time before giving up
    retry_s: float = 30.0            # [s] an agent avoids a flower it gave up for this long
    min_pad_s: float = 1.0           # [s] at least this long on the pad between flights
    takeoff_stagger_s: float = 0.0   # [s] agent i may first take off at i x this
    seek_flowers: bool = True        # False: take off and hover above the spot (policy "hover")
    fly: bool = True                 # False: stay on the pad (policy "none")

    @classmethod
    def from_scenario(cls, scn: Scenario, flowers: FlowerField | None = None, policy: str | None = None) -> "AllocatorParams":
        a = scn.control.allocator
        top = float(flowers.pos[:, 2].max()) if flowers is not None and flowers.n else 0.5
        cruise = a.cruise_height_m if a.cruise_height_m is not None else top + scn.task.hover_height_m + 0.3
        pol = policy or scn.control.policy
        return cls(return_case_c=a.return_case_c, resume_case_c=a.resume_case_c, cruise_height_m=float(cruise),
                   cool_in_field=a.cool_in_field,
                   cruise_speed_mps=a.cruise_speed_mps, hover_height_m=scn.task.hover_height_m,
                   seek_flowers=pol == "baseline", fly=pol != "none")


class BaselineAllocator:
    PAD, OUT, DWELL, RETURN, LAND, HOLD, DEAD = range(7)
    NAMES = ("pad", "out", "dwell", "return", "land", "hold", "dead")

    def __init__(self, ctl: Controller, task: TaskModel, home: np.ndarray, params: AllocatorParams | None = None):
        self.ctl = ctl
        self.task = task
        self.p = params or AllocatorParams()
        n = ctl.n
        self.n = n
        self.hive_home = np.asarray(home, float).reshape(n, 3).copy()  # pad spots (resting CoM)
        self.home = self.hive_home.copy()   # where the agent lands next: its pad spot or a field spot
        fl = task.flowers
        self.fpoint = np.c_[fl.pos[:, :2], fl.pos[:, 2] + self.p.hover_height_m]  # (F, 3) hover points
        self.state = np.full(n, self.PAD, np.int64)
        self.target = np.full(n, -1, np.int64)
        self.claimed_by = np.full(fl.n, -1, np.int64)
        self.cruise = self.p.cruise_height_m + self.p.layer_step_m * (np.arange(n) % max(1, self.p.layers))
        # path: up to 3 waypoints per agent, leg index, leg speeds
        self.path = np.zeros((n, 3, 3))
        self.speed = np.zeros((n, 3))
        self.n_legs = np.zeros(n, np.int64)
        self.leg = np.zeros(n, np.int64)
        self.t_state = np.zeros(n)          # [s] time the current phase started
        self.deadline = np.full(n, np.inf)  # [s] give up the current target after this
        self.pad_since = np.full(n, -np.inf)
        self.pad_since[:] = -np.inf
        self.earliest = np.arange(n) * self.p.takeoff_stagger_s
        self.avoid_until = {}               # (agent, flower) -> time
        self.visit_pending = np.full(n, -1, np.int64)
        # statistics
        self.sorties = np.zeros(n, np.int64)
        self.returns_hot = np.zeros(n, np.int64)
        self.landings = np.zeros(n, np.int64)
        self.given_up = 0
        self._t = 0.0
        self._hot_prev = None               # last sensed hotter-case temperature [°C] and its time
        self._t_prev = 0.0
        self.heat_rate = np.zeros(n)        # [K/s] filtered heating rate of the hotter sensed case
        ctl.phase[:] = Controller.OFF
        ctl.setpoint[:] = self.home
        ctl.sp_vel[:] = 0.0

    # ------------------------------------------------------------------ bookkeeping
    def _release(self, idx) -> None:
        idx = np.asarray(idx, np.int64)
        if idx.size == 0:
            return
        f = self.target[idx]
        f = f[f >= 0]
        mine = np.isin(self.claimed_by, idx)
        self.claimed_by[mine] = -1
        self.target[idx] = -1

    def _set_path(self, i: int, wps: list, speeds: list) -> None:
        k = len(wps)
        self.path[i, :k] = wps
        self.speed[i, :k] = speeds
        self.n_legs[i] = k
        self.leg[i] = 0

    def _path_time(self, i: int, start: np.ndarray) -> float:
        """[s] the set point's time along agent i's path from `start` (its legs at their speeds)."""
        pts = np.vstack([start, self.path[i, :self.n_legs[i]]])
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1) / self.speed[i, :self.n_legs[i]]))

    def _return_deadline(self, i: int, pos: np.ndarray, t: float) -> None:
        """A flight to land goes on past its waypoints after its set point's time along the path plus
        `home_margin_s`, without waiting for the sensed position to come within `leg_tolerance_m` of
        each: a vehicle held off its set point (a steady wind against the clamped integrators, the
        motors weaker when hot) would otherwise hover there heating until its motors burn out."""
        self.deadline[i] = t + self._path_time(i, pos) + self.p.home_margin_s

    def _choose(self, i: int, pos: np.ndarray, t: float) -> int:
        """Nearest suitable flower for agent i at sensed position pos, or -1."""
        task, fl = self.task, self.task.flowers
        free = (~task.flower_pollinated) & (self.claimed_by < 0)
        if not free.any():
            return -1
        for (a, f), until in list(self.avoid_until.items()):
            if until <= t:
                del self.avoid_until[(a, f)]
            elif a == i:
                free[f] = False
        d = np.linalg.norm(self.fpoint - pos, axis=1)
        load, src, mixed = task.load[i], task.load_source[i], task.load_mixed[i]
        carried = np.flatnonzero(load > 1e-9)
        if carried.size:  # deliver: same species, not the source of the load
            ok = free & np.isin(fl.species, carried)
            s = fl.species
            own_src = (~mixed[s]) & (src[s] == np.arange(fl.n))
            ok &= ~own_src
            if ok.any():
                return int(np.argmin(np.where(ok, d, np.inf)))
        ok = free & (task.flower_pollen > 1e-9)  # pick up: an unpollinated flower that still gives pollen
        if ok.any():
            return int(np.argmin(np.where(ok, d, np.inf)))
        if carried.size:
            return -1
        return -1

    def _go_flower(self, i: int, f: int, pos: np.ndarray, t: float, from_pad: bool) -> None:
        p = self.p
        self.target[i] = f
        self.claimed_by[f] = i
        fp = self.fpoint[f]
        hop = float(np.hypot(*(fp[:2] - pos[:2])))
        if from_pad or hop > p.hop_direct_m:
            c = max(self.cruise[i], fp[2], pos[2])
            self._set_path(i, [[pos[0], pos[1], c], [fp[0], fp[1], c], fp],
                           [p.climb_speed_mps, p.cruise_speed_mps, p.climb_speed_mps])
            length = (c - pos[2]) / p.climb_speed_mps + hop / p.cruise_speed_mps + (c - fp[2]) / p.climb_speed_mps
        else:
            self._set_path(i, [fp], [p.cruise_speed_mps])
            length = float(np.linalg.norm(fp - pos)) / p.cruise_speed_mps
        self.state[i] = self.OUT
        self.t_state[i] = t
        self.deadline[i] = t + length + p.transit_timeout_s

    def _field_spot(self, i: int, pos: np.ndarray) -> np.ndarray:
        """A ground spot near `pos` at least field_clearance_m from every flower and from every other
        agent's landing spot (rings of 8 points, 0.15 m apart, nearest first)."""
        c = self.p.field_clearance_m
        fl = self.task.flowers.pos[:, :2]
        others = np.delete(self.home[:, :2], i, axis=0)
        for r in np.arange(0.0, 2.01, 0.15):
            ang = np.arange(8) * (np.pi / 4) if r > 0 else np.zeros(1)
            cand = pos[:2] + r * np.stack([np.cos(ang), np.sin(ang)], 1)
            ok = np.ones(len(cand), bool)
            if len(fl):
                ok &= np.min(np.linalg.norm(cand[:, None] - fl[None], axis=2), axis=1) >= c
            if len(others):
                ok &= np.min(np.linalg.norm(cand[:, None] - others[None], axis=2), axis=1) >= c
            if ok.any():
                return cand[np.flatnonzero(ok)[0]]
        return self.hive_home[i, :2]

    def _land_here(self, i: int, pos: np.ndarray, t: float) -> None:
        """Land to cool on the ground near `pos` (cool_in_field)."""
        p = self.p
        self._release([i])
        xy = self._field_spot(i, pos)
        self.home[i] = [xy[0], xy[1], self.hive_home[i, 2]]
        z = max(pos[2], p.land_start_z_m)
        self._set_path(i, [[pos[0], pos[1], z], [xy[0], xy[1], z], [xy[0], xy[1], p.land_start_z_m]],
                       [p.climb_speed_mps, p.cruise_speed_mps, p.climb_speed_mps])
        self.state[i] = self.RETURN
        self.t_state[i] = t
        self._return_deadline(i, pos, t)

    def _go_home(self, i: int, pos: np.ndarray, t: float) -> None:
        p = self.p
        self._release([i])
        self.home[i] = self.hive_home[i]
        h = self.home[i]
        c = max(self.cruise[i], pos[2])
        self._set_path(i, [[pos[0], pos[1], c], [h[0], h[1], c], [h[0], h[1], p.land_start_z_m]],
                       [p.climb_speed_mps, p.cruise_speed_mps, p.climb_speed_mps])
        self.state[i] = self.RETURN
        self.t_state[i] = t
        self._return_deadline(i, pos, t)

    def time_home(self, pos: np.ndarray) -> np.ndarray:
        """(N,) [s] the flight from `pos` (N, 3) home to each agent's pad spot along _go_home's path:
        climb to the cruise height, transit, descent to land_start_z_m, final descent, plus the margin."""
        p = self.p
        if p.cool_in_field:   # straight down beside the flowers (at most a short sideways step)
            z = np.maximum(pos[:, 2], p.land_start_z_m)
            return ((z - p.land_start_z_m) / p.climb_speed_mps + p.field_clearance_m / p.cruise_speed_mps
                    + max(p.land_start_z_m - p.touchdown_z_m, 0.0) / p.land_speed_mps + p.home_margin_s)
        c = np.maximum(self.cruise, pos[:, 2])
        d_xy = np.hypot(*(pos[:, :2] - self.home[:, :2]).T)
        return ((c - pos[:, 2]) / p.climb_speed_mps + d_xy / p.cruise_speed_mps
                + (c - p.land_start_z_m) / p.climb_speed_mps
                + max(p.land_start_z_m - p.touchdown_z_m, 0.0) / p.land_speed_mps + p.home_margin_s)

    def _take_off(self, idx: np.ndarray, m: Measurement) -> None:
        ctl = self.ctl
        ctl.phase[idx] = Controller.HOVER
        ctl.int_att[idx] = 0.0
        ctl.int_z[idx] = 0.0
        ctl.int_xy[idx] = 0.0
        ctl.setpoint[idx] = m.pos[idx]
        ctl.sp_vel[idx] = 0.0
        self.sorties[idx] += 1

    # ------------------------------------------------------------------ one control update
    def notify(self, visits: np.ndarray) -> None:
        """Visits completed during the last task step ((N,) flower index or -1, StepResult.visits)."""
        self.visit_pending = np.where(visits >= 0, visits, self.visit_pending)

    def update(self, m: Measurement, t: float, dt: float) -> None:
        p, ctl, task = self.p, self.ctl, self.task
        self._t = t
        if not m.valid:
            return
        pos = m.pos
        hot = m.T_case.max(axis=1)
        if self._hot_prev is not None and t > self._t_prev:
            a = min(1.0, (t - self._t_prev) / p.rate_tau_s)
            self.heat_rate += a * ((hot - self._hot_prev) / (t - self._t_prev) - self.heat_rate)
        self._hot_prev, self._t_prev = hot.copy(), t
        # agents out of the game: motors off
        dead = ~task.alive & (self.state != self.DEAD)
        if dead.any():
            idx = np.flatnonzero(dead)
            self._release(idx)
            self.state[idx] = self.DEAD
            ctl.phase[idx] = Controller.OFF
        # --- visits registered by the task model
        done = (self.state == self.DWELL) & (self.visit_pending >= 0) & (self.visit_pending == self.target)
        self.visit_pending[:] = -1
        # --- timeouts (approach or dwell took too long): give the flower up for a while
        late = np.isin(self.state, (self.OUT, self.DWELL)) & (t > self.deadline)
        for i in np.flatnonzero(late):
            self.avoid_until[(int(i), int(self.target[i]))] = t + p.retry_s
            self.given_up += 1
        # --- too hot: go home
        flying = np.isin(self.state, (self.OUT, self.DWELL, self.HOLD))
        hot_at_home = hot + np.maximum(self.heat_rate, 0.0) * self.time_home(pos)
        go_home = flying & ((hot >= p.return_case_c) | (hot_at_home >= p.return_case_c))
        self.returns_hot += go_home
        for i in np.flatnonzero(go_home):
            if p.cool_in_field and p.seek_flowers:
                self._land_here(int(i), pos[i], t)
            else:
                self._go_home(int(i), pos[i], t)
        # --- next flower (after a visit or a timeout)
        need = (done | late) & ~go_home
        if need.any():
            self._release(np.flatnonzero(need))
        for i in np.flatnonzero(need):
            f = self._choose(int(i), pos[i], t) if p.seek_flowers else -1
            if f >= 0:
                self._go_flower(int(i), f, pos[i], t, from_pad=False)
            elif p.cool_in_field:   # nothing to do now: land where it is and wait (cooling) for a flower
                self._land_here(int(i), pos[i], t)
            else:
                self._go_home(int(i), pos[i], t)
        # --- take off from the pad when cool
        ready = (self.state == self.PAD) & p.fly & (m.T_case.max(axis=1) < p.resume_case_c) & \
                (t - self.pad_since >= p.min_pad_s) & (t >= self.earliest)
        if ready.any():
            idx = np.flatnonzero(ready)
            for i in idx:
                if p.seek_flowers:
                    f = self._choose(int(i), pos[i], t)
                    if f < 0:
                        ready[i] = False
                        continue
                    in_field = bool(np.any(self.home[i, :2] != self.hive_home[i, :2]))
                    far = float(np.hypot(*(self.fpoint[f, :2] - pos[i, :2]))) > p.hop_direct_m
                    self._go_flower(int(i), f, pos[i], t, from_pad=far or not in_field)
                else:
                    h = pos[i]
                    self._set_path(int(i), [[h[0], h[1], self.cruise[i]]], [p.climb_speed_mps])
                    self.state[i] = self.HOLD
                    self.deadline[i] = np.inf
            idx = np.flatnonzero(ready)
            self._take_off(idx, m)
        # --- move the set points along the paths (all agents at once)
        moving = np.isin(self.state, (self.OUT, self.RETURN, self.HOLD))
        rows = np.arange(self.n)
        leg = np.minimum(self.leg, np.maximum(self.n_legs - 1, 0))
        goal = self.path[rows, leg]
        spd = self.speed[rows, leg]
        d = goal - ctl.setpoint
        dist = np.linalg.norm(d, axis=1)
        stepl = np.minimum(dist, spd * dt)
        u = d / np.maximum(dist, 1e-12)[:, None]
        mv = moving & (dist > 1e-9)
        ctl.setpoint[mv] += u[mv] * stepl[mv, None]
        ctl.sp_vel[:] = 0.0
        full = mv & (dist > spd * dt)
        ctl.sp_vel[full] = u[full] * spd[full, None]
        at_goal = moving & (dist <= spd * dt + 1e-9)
        err = np.linalg.norm(pos - goal, axis=1)
        last = self.leg >= self.n_legs - 1
        late_home = (self.state == self.RETURN) & (t > self.deadline)   # _return_deadline
        nxt = at_goal & ~last & ((err < p.leg_tolerance_m) | late_home)
        self.leg[nxt] += 1
        arrived = at_goal & last & ((err < np.where(self.state == self.OUT, p.arrive_tolerance_m, p.leg_tolerance_m))
                                    | late_home)
        # arrived at a flower: dwell (deadline: the flower's dwell time + timeout)
        a_out = np.flatnonzero(arrived & (self.state == self.OUT))
        self.state[a_out] = self.DWELL
        self.t_state[a_out] = t
        if a_out.size:
            self.deadline[a_out] = t + task.flowers.dwell[self.target[a_out]] + p.dwell_timeout_s
        # arrived above the pad spot: final descent
        a_ret = np.flatnonzero(arrived & (self.state == self.RETURN))
        self.state[a_ret] = self.LAND
        self.t_state[a_ret] = t
        # --- landing: descend at land speed, motors off at touchdown
        landing = self.state == self.LAND
        if landing.any():
            idx = np.flatnonzero(landing)
            ctl.setpoint[idx, :2] = self.home[idx, :2]
            ctl.setpoint[idx, 2] = np.maximum(ctl.setpoint[idx, 2] - p.land_speed_mps * dt, p.touchdown_z_m - 0.05)
            ctl.sp_vel[idx] = [0.0, 0.0, -p.land_speed_mps]
            down = idx[pos[idx, 2] <= p.touchdown_z_m]
            if down.size:
                ctl.phase[down] = Controller.OFF
                self.state[down] = self.PAD
                self.pad_since[down] = t
                self.landings[down] += 1
        # on the pad (motors off): keep the set point at the sensed position (no integrator wind-up)
        off = np.isin(self.state, (self.PAD, self.DEAD))
        ctl.setpoint[off] = pos[off]
        ctl.sp_vel[off] = 0.0
        ctl.int_att[off] = 0.0
        ctl.int_z[off] = 0.0
        ctl.int_xy[off] = 0.0

    # ------------------------------------------------------------------ reporting
    def counts(self) -> dict:
        return {"sorties": int(self.sorties.sum()), "hot_returns": int(self.returns_hot.sum()),
                "landings": int(self.landings.sum()), "flowers_given_up": int(self.given_up),
                "states": {name: int(np.sum(self.state == k)) for k, name in enumerate(self.NAMES)}}
