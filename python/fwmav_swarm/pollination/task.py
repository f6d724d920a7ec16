"""The pollination task, vectorised over vehicles and flowers (no Python loop over vehicles per step).

    flowers = generate_flowers(scn)                      # FlowerField, seeded by simulation.seed
    task = TaskModel.from_scenario(scn, flowers)
    res = task.step(pos, vel_world, T_case, events, dt, p_elec)   # plain arrays, no controller needed
    res.reward, res.terms["pollination"], res.terminated, task.status

Rules (docs/scenarios.md, "Task rules"):
- A vehicle is *at* a flower when its CoM is within the flower's `radius_m` horizontally and within
  `task.vertical_tolerance_m` of `flower height + task.hover_height_m` vertically (the nearest such
  flower counts). While at the same flower with speed <= `task.visit_speed_max_mps` its dwell timer
  runs; moving faster resets it; moving to another flower or away restarts it. When it reaches the
  flower's `dwell_s` the visit is complete (once: the vehicle must leave the flower before it can
  visit it again). A complete visit first *delivers*: pollen of the flower's species carried from
  ANOTHER flower (`deliver_units`, at most what is carried) lands on it; a flower that has received
  `pollen_needed` is pollinated. It then *picks up* `pickup_units` of the flower's own pollen (at
  most what the flower has left and what the vehicle can still carry, `vehicle_pollen_capacity`).
  Loads are tagged by species and by the flower they came from (a load picked up at two or more
  flowers counts as foreign everywhere); pollen of one species never pollinates another.
- Collisions: two live vehicles closer than 2 x `collision_radius_m` (bounding spheres of the wing
  span) are in contact; each new contact counts once for both (optionally ending both).
- Ground impact: the engine's `crashed` event (approach speed above the crash speed at contact,
  checked every substep), or a sample at contact height falling faster than `impact_speed_mps`.
  Engine divergence (`diverged`) also ends a vehicle (counted as a crash, status DIVERGED).
- Burn-out: a motor case at or above `burnout_case_c`, or (optionally) the engine's `winding_limit`.
- Crashed, diverged and burnt-out vehicles are out: no more visits, contacts or rewards.
- A live vehicle resting (engine `landed` event, or at contact height slower than `landed_speed_mps`)
  within a hive pad is ON_HIVE (cooling: the thermal model keeps running); resting elsewhere ON_GROUND.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from .scenario import Scenario, ScenarioError, Task, hex_spots
from ..swarm import EVENT_BITS

REWARD_TERMS = ("pollination", "delivery", "pickup", "visit", "collision", "crash", "burnout", "energy", "thermal", "alive",
                "approach", "hover")


class Status(IntEnum):
    AIRBORNE = 0
    ON_HIVE = 1
    ON_GROUND = 2
    CRASHED = 3
    BURNT_OUT = 4
    DIVERGED = 5


ALIVE = (Status.AIRBORNE, Status.ON_HIVE, Status.ON_GROUND)


# ---------------------------------------------------------------------------------------------------- flowers
@dataclass
class FlowerField:
    """F flowers as arrays. pos (F, 3) [m]: x, y and the flower's height above the ground."""
    pos: np.ndarray
    species: np.ndarray            # (F,) index into species_names
    radius: np.ndarray             # (F,) [m]
    dwell: np.ndarray              # (F,) [s]
    capacity: np.ndarray           # (F,) [pollen units] the flower can give away in total
    needed: np.ndarray             # (F,) [pollen units] to be pollinated
    species_names: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return len(self.pos)

    @classmethod
    def concat(cls, fields: list) -> "FlowerField":
        """The flowers of `fields` (of one scenario: the same species) one after another."""
        return cls(*(np.concatenate([getattr(f, k) for f in fields]) for k in
                     ("pos", "species", "radius", "dwell", "capacity", "needed")), fields[0].species_names)

    @classmethod
    def from_arrays(cls, pos, species, species_names, radius=0.15, dwell=2.0, capacity=3.0, needed=1.0) -> "FlowerField":
        pos = np.asarray(pos, float).reshape(-1, 3)
        F = len(pos)
        b = lambda x: np.broadcast_to(np.asarray(x, float), (F,)).copy()  # noqa: E731
        return cls(pos, np.broadcast_to(np.asarray(species, int), (F,)).copy(), b(radius), b(dwell), b(capacity),
                   b(needed), tuple(species_names))


def _disc(rng, n, r):
    rad = r * np.sqrt(rng.uniform(0, 1, n))
    ang = rng.uniform(0, 2 * np.pi, n)
    return np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)


def _rot(xy, deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return xy @ np.array([[c, s], [-s, c]])


PLACEMENT_ATTEMPTS = 20   # placements of a jammed patch before generate_flowers gives up


def generate_flowers(scn: Scenario, seed: int | None = None) -> FlowerField:
    """The scenario's flowers: the explicit ones, then each patch (seeded: simulation.seed unless
    `seed`). Candidates outside the field or closer than the patch's min_spacing_m to an accepted
    flower of the same patch are redrawn; ScenarioError if a patch cannot be filled."""
    fl = scn.flowers
    names = tuple(sp.name for sp in fl.species)
    idx = {n: i for i, n in enumerate(names)}
    X, Y = scn.world.field_size_m
    rng = np.random.default_rng([int(scn.simulation.seed if seed is None else seed), 0x464C4F57])  # "FLOW"
    pos, spc = [], []
    for f in fl.explicit:
        pos.append([f.position_m[0], f.position_m[1], f.height_m])
        spc.append(idx[f.species] if f.species is not None else 0)
    for pi, p in enumerate(fl.patches):
        key = f"flowers.patches.{pi}"
        sp_list = [idx[s] for s in p.species] if p.species else list(range(len(names)))
        frac = np.asarray(p.fractions if p.fractions else [1.0] * len(sp_list), float)
        frac = frac / frac.sum()
        c = np.asarray(p.center_m, float)
        if p.shape == "rows":
            rows = (np.arange(p.n_rows) - (p.n_rows - 1) / 2) * p.row_spacing_m
            along = (np.arange(p.plants_per_row) - (p.plants_per_row - 1) / 2) * p.plant_spacing_m
            A, R = np.meshgrid(along, rows)
            plants = c + _rot(np.stack([A.ravel(), R.ravel()], 1), p.angle_deg)
            row_of = np.repeat(np.arange(p.n_rows), p.plants_per_row)
            if np.any((plants[:, 0] < 0) | (plants[:, 0] > X) | (plants[:, 1] < 0) | (plants[:, 1] > Y)):
                raise ScenarioError(scn.source_path, [(key, f"some plants of the rows lie outside the field "
                                                            f"(world.field_size_m = {list(scn.world.field_size_m)})")])
            anchors = np.repeat(plants, p.flowers_per_plant, axis=0)
            radius = p.canopy_radius_m
            if p.species_by_row:
                sp_of = np.repeat(np.asarray(sp_list)[row_of % len(sp_list)], p.flowers_per_plant)
            else:
                sp_of = rng.choice(sp_list, size=len(anchors), p=frac)
        else:
            anchors = np.repeat(c[None], p.count, axis=0)
            radius = p.radius_m
            sp_of = rng.choice(sp_list, size=p.count, p=frac)
        # random sequential placement; a patch that jams (a flower finds no free spot in 1000 draws)
        # is placed again from its first flower, continuing the same random stream (up to 20 times),
        # so fields that place at the first attempt are unchanged
        for attempt in range(PLACEMENT_ATTEMPTS):
            accepted: list[np.ndarray] = []
            for a in anchors:
                for _ in range(1000):
                    if p.shape == "rect":
                        off = _rot(rng.uniform(-0.5, 0.5, 2) * np.asarray(p.size_m), p.angle_deg)
                    else:
                        off = _disc(rng, 1, radius)[0]
                    q = a + off
                    if not (0 <= q[0] <= X and 0 <= q[1] <= Y):
                        continue
                    if p.min_spacing_m > 0 and accepted:
                        if np.min(np.hypot(*(np.asarray(accepted) - q).T)) < p.min_spacing_m:
                            continue
                    accepted.append(q)
                    break
                else:
                    break           # jammed: this attempt fails
            else:
                break               # every flower placed
        else:
            raise ScenarioError(scn.source_path, [(f"{key}.min_spacing_m",
                                                   f"cannot place the patch's flowers {p.min_spacing_m:g} m apart "
                                                   f"inside the field ({PLACEMENT_ATTEMPTS} attempts); enlarge the "
                                                   f"patch or lower min_spacing_m / count")])
        h = rng.uniform(p.height_m[0], p.height_m[1], len(accepted))
        pos += [[q[0], q[1], hh] for q, hh in zip(accepted, h)]
        spc += list(sp_of)
    species = np.asarray(spc, int)
    S = fl.species
    get = lambda attr: np.asarray([getattr(S[i], attr) for i in species], float).reshape(-1)  # noqa: E731
    return FlowerField(np.asarray(pos, float).reshape(-1, 3), species, get("radius_m"), get("dwell_s"),
                       get("pollen_capacity"), get("pollen_needed"), names)


# ---------------------------------------------------------------------------------------------------- set-up helpers
def resting_height(vehicle) -> float:
    """CoM height [m] of the vehicle resting upright on the ground (its lowest contact point at z = 0)."""
    from ..engine_params import contact_points
    return float(-min(contact_points(vehicle)[2::3]))


def half_span(vehicle) -> float:
    """Half the wing span [m]: wing offset + wing length (0.105 m for the thesis vehicle)."""
    w = vehicle.p["wing"]
    return float(w["offset"] + w["length"])


def initial_positions(scn: Scenario, rest_height: float, seed: int | None = None) -> np.ndarray:
    """Start positions (N, 3) [m] of the scenario's placement; z = placement.height_m or rest_height."""
    pl, n = scn.swarm.placement, scn.swarm.n_vehicles
    z = rest_height if pl.height_m is None else pl.height_m
    rng = np.random.default_rng([int(scn.simulation.seed if seed is None else seed), 0x504C4143])  # "PLAC"
    if pl.mode == "explicit":
        return np.asarray(pl.positions_m, float).reshape(n, 3)
    if pl.mode == "hive":
        spots = [np.asarray(h.position_m) + hex_spots(h.radius_m, pl.spacing_m) for h in scn.hives]
        xy, k = [], [0] * len(spots)
        while len(xy) < n:  # round robin over hives, nearest-the-centre spots first
            for j, sp in enumerate(spots):
                if len(xy) < n and k[j] < len(sp):
                    xy.append(sp[k[j]])
                    k[j] += 1
        xy = np.asarray(xy)
    elif pl.mode == "grid":
        c = np.asarray(pl.center_m if pl.center_m is not None else scn.hives[0].position_m, float)
        m = int(math.ceil(math.sqrt(n)))
        g = (np.arange(m) - (m - 1) / 2) * pl.spacing_m
        G = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
        xy = c + G[np.argsort(np.hypot(G[:, 0], G[:, 1]), kind="stable")[:n]]
    else:  # random, at least spacing_m apart
        X, Y = scn.world.field_size_m
        pts: list[np.ndarray] = []
        tries = 0
        while len(pts) < n:
            q = rng.uniform([0, 0], [X, Y])
            tries += 1
            if tries > 1000 * n:
                raise ScenarioError(scn.source_path, [("swarm.placement.spacing_m", "cannot place the vehicles this far apart in the field")])
            if pts and np.min(np.hypot(*(np.asarray(pts) - q).T)) < pl.spacing_m:
                continue
            pts.append(q)
        xy = np.asarray(pts)
    return np.column_stack([xy, np.full(n, z)])


def build_swarm(scn: Scenario, vehicle=None, threads: int | None = None):
    """The scenario's Swarm (free flight, its dt, variation seed and vehicle) at the start positions."""
    from ..swarm import Swarm
    v = vehicle if vehicle is not None else scn.load_vehicle()
    s = Swarm(v, n=scn.swarm.n_vehicles, mode="free", dt=scn.dt,
              threads=scn.simulation.threads if threads is None else threads, variation_seed=scn.variation_seed)
    s.reset(positions=initial_positions(scn, resting_height(v)))
    return s


# ---------------------------------------------------------------------------------------------------- task model
@dataclass
class StepResult:
    reward: np.ndarray                      # (N,) this step's reward per vehicle
    terms: dict[str, np.ndarray]            # name -> (N,) unweighted amount of each reward term this step
    terminated: np.ndarray                  # (N,) bool: ended during this step (crashed, diverged, burnt out)
    visits: np.ndarray                      # (N,) flower index of a visit completed this step, -1 none
    pollinated: np.ndarray                  # (K,) flowers pollinated during this step


@dataclass
class TaskModel:
    """Per-flower and per-vehicle task state, advanced by `step` from plain arrays."""
    flowers: FlowerField
    hives_xy: np.ndarray                    # (H, 2) [m]
    hives_radius: np.ndarray                # (H,) [m]
    n_vehicles: int
    cfg: Task = field(default_factory=Task)
    collision_radius_m: float = 0.105
    impact_speed_mps: float = 1.0
    burnout_case_c: float = 80.0
    rest_height_m: float = 0.1525           # CoM height when resting on the ground [m]
    # E copies of one scenario in one model (the vectorised env, envs.vector): `flowers` holds the
    # copies' fields one after another (F each), the vehicle rows are copy-major (n_vehicles each).
    # Copies never interact; flower indices in the state and in StepResult.visits are the copy's own
    # (0..F-1), StepResult.pollinated holds indices into `flowers`. time, n_steps and
    # collisions_total are then (E,) arrays.
    copies: int = 1

    def __post_init__(self):
        if isinstance(self.copies, bool) or not isinstance(self.copies, (int, np.integer)) or self.copies < 1:
            raise ValueError(f"copies: expected a positive integer number of scenario copies, got {self.copies!r}")
        E = int(self.copies)
        F, N = self.flowers.n // E, int(self.n_vehicles)
        if F * E != self.flowers.n:
            raise ValueError(f"copies: {E} copies need a multiple of {E} flowers, got {self.flowers.n}")
        M = E * N
        S = max(1, len(self.flowers.species_names))
        self.hives_xy = np.asarray(self.hives_xy, float).reshape(-1, 2)
        self.hives_radius = np.broadcast_to(np.asarray(self.hives_radius, float), (len(self.hives_xy),)).copy()
        self._n_flowers, self._rows = F, M
        self._vcopy = np.repeat(np.arange(E), N)          # copy of each vehicle row
        self._fbase = self._vcopy * F                       # its flowers' offset in `flowers`
        self._fcopy = np.repeat(np.arange(E), F)
        self._vp, self._xi = None, None      # built when first needed
        F, N = self.flowers.n, M        # the state below: every copy's flowers and vehicles
        # flowers
        self.flower_visits = np.zeros(F, np.int64)
        self.flower_received = np.zeros(F)             # [pollen units] foreign same-species pollen received
        self.flower_pollen = self.flowers.capacity.astype(float).copy()  # [pollen units] left to give
        self.flower_pollinated = np.zeros(F, bool)
        self.flower_pollinated_at = np.full(F, np.nan)  # [s]
        # vehicles
        self.status = np.full(N, int(Status.AIRBORNE), np.int8)
        self.load = np.zeros((N, S))                   # [pollen units] per species
        self.load_source = np.full((N, S), -1, np.int64)
        self.load_mixed = np.zeros((N, S), bool)
        self.visits = np.zeros(N, np.int64)
        self.deliveries = np.zeros(N)                  # [pollen units] delivered to other flowers
        self.pollinations = np.zeros(N, np.int64)      # flowers this vehicle pollinated
        self.collisions = np.zeros(N, np.int64)
        self.energy_j = np.zeros(N)
        self.thermal_ks = np.zeros(N)                  # [K s] above the soft limit
        self.peak_case_c = np.full(N, -np.inf)
        self.time_on_hive_s = np.zeros(N)
        self.dwell_flower = np.full(N, -1, np.int64)
        self.dwell_time = np.zeros(N)
        self.latched = np.zeros(N, bool)
        self._approach_pos = np.zeros((N, 3))          # (N, 3) [m] positions of the last step (approach term)
        self._approach_ok = np.zeros(E, bool)          # per copy: _approach_pos holds them
        self.reward_total = np.zeros(N)
        self.ended_at = np.full(N, np.nan)             # [s]
        self.time = 0.0 if E == 1 else np.zeros(E)
        self.n_steps = 0 if E == 1 else np.zeros(E, np.int64)
        self.collisions_total = 0 if E == 1 else np.zeros(E, np.int64)
        self._contacts = np.zeros(0, np.int64)         # pair keys i * N + j of current contacts

    def __setstate__(self, d):   # checkpoints of older versions (one copy, no copy-aware fields)
        self.__dict__.update(d)
        self.__dict__.pop("_tree", None)                  # the k-d tree of older versions (not used now)
        self._vp, self._xi = None, None
        if "copies" not in d:
            self.copies = 1
            N = int(self.n_vehicles)
            self._n_flowers, self._rows = self.flowers.n, N
            self._vcopy = np.zeros(N, np.int64)
            self._fbase = np.zeros(N, np.int64)
            self._fcopy = np.zeros(self.flowers.n, np.int64)
            ap = d.get("_approach_pos")
            self._approach_ok = np.array([ap is not None])
            self._approach_pos = np.zeros((N, 3)) if ap is None else ap

    def load_copy(self, e: int, task: "TaskModel") -> None:
        """Puts `task` (a fresh one-copy TaskModel of the same scenario: its flowers and state) into
        copy e of this model."""
        N, F = int(self.n_vehicles), self._n_flowers
        v, f = slice(e * N, (e + 1) * N), slice(e * F, (e + 1) * F)
        for k in ("pos", "species", "radius", "dwell", "capacity", "needed"):
            getattr(self.flowers, k)[f] = getattr(task.flowers, k)
        for k in self._VEHICLE_STATE:
            getattr(self, k)[v] = getattr(task, k)
        for k in self._FLOWER_STATE:
            getattr(self, k)[f] = getattr(task, k)
        self._approach_ok[e] = bool(task._approach_ok[0])
        if self.copies == 1:
            self.time, self.n_steps, self.collisions_total = task.time, task.n_steps, task.collisions_total
        else:
            self.time[e], self.n_steps[e], self.collisions_total[e] = task.time, task.n_steps, task.collisions_total
        M = self._rows
        self._contacts = self._contacts[self._vcopy[self._contacts // M] != e]
        self._vp = None                      # rebuilt when next needed
        if getattr(self, "_xi", None) is not None:   # the x index: only this copy's part
            order, xs, _ = self._xi
            x = self.flowers.pos[f, 0]
            o = np.argsort(x, kind="stable")          # as _x_index's lexsort orders a copy
            order[f], xs[f] = o, x[o]
            self._xi = (order, xs, self._x_cut())

    _VEHICLE_STATE = ("status", "load", "load_source", "load_mixed", "visits", "deliveries", "pollinations", "collisions",
                      "energy_j", "thermal_ks", "peak_case_c", "time_on_hive_s", "dwell_flower", "dwell_time", "latched",
                      "_approach_pos", "reward_total", "ended_at")
    _FLOWER_STATE = ("flower_visits", "flower_received", "flower_pollen", "flower_pollinated", "flower_pollinated_at")

    def view(self, e: int, flowers: FlowerField) -> "TaskModel":
        """Copy e as a one-copy TaskModel whose state arrays are views of this model's (for reading:
        observations, state; `flowers` is the copy's own field). Its time, n_steps and
        collisions_total are not kept up to date."""
        N, F = int(self.n_vehicles), self._n_flowers
        v = object.__new__(TaskModel)
        v.__dict__.update(self.__dict__)
        vs, fs = slice(e * N, (e + 1) * N), slice(e * F, (e + 1) * F)
        for k in self._VEHICLE_STATE:
            setattr(v, k, getattr(self, k)[vs])
        for k in self._FLOWER_STATE:
            setattr(v, k, getattr(self, k)[fs])
        v.flowers, v.copies, v._rows = flowers, 1, N
        v._vcopy, v._fbase, v._fcopy = np.zeros(N, np.int64), np.zeros(N, np.int64), np.zeros(F, np.int64)
        v._approach_ok = self._approach_ok[e:e + 1]
        t, n, c = (self.time, self.n_steps, self.collisions_total) if self.copies == 1 else \
            (self.time[e], self.n_steps[e], self.collisions_total[e])
        v.time, v.n_steps, v.collisions_total = float(t), int(n), int(c)
        v._vp, v._xi = None, None
        return v

    @classmethod
    def from_scenario(cls, scn: Scenario, flowers: FlowerField | None = None, vehicle=None, copies: int = 1) -> "TaskModel":
        v = vehicle if vehicle is not None else scn.load_vehicle()
        t = scn.task
        crash = scn.crash_speed_mps if scn.crash_speed_mps is not None else v.p["ground"]["crash_speed"]
        return cls(flowers=flowers if flowers is not None else generate_flowers(scn),
                   hives_xy=np.asarray([h.position_m for h in scn.hives], float),
                   hives_radius=np.asarray([h.radius_m for h in scn.hives], float),
                   n_vehicles=scn.swarm.n_vehicles, cfg=t,
                   collision_radius_m=t.collision_radius_m if t.collision_radius_m is not None else half_span(v),
                   impact_speed_mps=float(crash),
                   burnout_case_c=t.burnout_case_c if t.burnout_case_c is not None else v.p["thermal"]["case_limit"],
                   rest_height_m=resting_height(v), copies=copies)

    # ------------------------------------------------------------------ derived state
    @property
    def alive(self) -> np.ndarray:
        return self.status <= int(Status.ON_GROUND)

    def nearest_flowers(self, pos, k: int, prefer=None) -> np.ndarray:
        """(rows, k) the copy's own indices of the k flowers whose visit points are nearest to each
        vehicle row's position pos (rows, 3) [m], nearest first (equal distances: lower index first);
        prefer (rows, F) bool: those flowers first (each part nearest first). All pairs of a copy in
        C++ (cpp/include/fwmav/neighbours.hpp); k <= the flowers of a copy."""
        from .. import _engine
        return _engine.nearest_in_groups(np.ascontiguousarray(pos, float), self.visit_points, self._fbase,
                                         self._n_flowers, prefer=None if prefer is None else prefer.astype(np.uint8), k=k)

    def _own_flowers(self, idx=None) -> tuple[np.ndarray, np.ndarray]:
        """(local, global) flower indices, each (rows, K): idx (rows, K) of each vehicle's own copy
        (None: all F of them) and the same flowers' indices into `flowers` and the flower arrays."""
        N, F = self._rows, self._n_flowers
        fi = np.broadcast_to(np.arange(F), (N, F)) if idx is None else np.asarray(idx)
        return fi, (fi if self.copies == 1 else fi + self._fbase[:, None])

    @property
    def n_pollinated(self) -> int:
        return int(self.flower_pollinated.sum())

    def counts(self) -> dict:
        st = self.status
        return {
            "flowers_total": int(self.flowers.n),
            "flowers_pollinated": self.n_pollinated,
            "visits": int(self.visits.sum()),
            "collisions": int(self.collisions_total),
            "crashes": int(np.sum((st == Status.CRASHED) | (st == Status.DIVERGED))),
            "diverged": int(np.sum(st == Status.DIVERGED)),
            "burnt_out": int(np.sum(st == Status.BURNT_OUT)),
            "pollen_delivered": float(self.deliveries.sum()),
            "pollen_picked_up": float(np.sum(self.flowers.capacity - self.flower_pollen)),
            "pollen_carried": float(self.load.sum()),
            "energy_j": float(self.energy_j.sum()),
            "peak_case_temp_c": float(np.max(self.peak_case_c)) if self.n_vehicles else float("nan"),
            "reward_total": float(self.reward_total.sum()),
            "vehicles_alive": int(self.alive.sum()),
        }

    def _x_index(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Each copy's flowers sorted by x (flowers_at looks only at those within the largest zone
        radius in x): (local indices (E F,), their x (E F,) [m], the cut [m]); load_copy redoes the
        part of the copy whose flowers it changes."""
        if getattr(self, "_xi", None) is None:
            x = self.flowers.pos[:, 0]
            g = np.lexsort((x, self._fcopy))                       # by copy, then x
            local = g - self._fcopy[g] * self._n_flowers
            self._xi = (local.astype(np.int64), np.ascontiguousarray(x[g]), self._x_cut())
        return self._xi

    def _x_cut(self) -> float:
        """[m] how far in x flowers_at looks: the largest zone radius, widened against rounding."""
        rmax = float(self.flowers.radius.max()) if self.flowers.n else 0.0
        return rmax * (1.0 + 1e-9) + 1e-12

    @property
    def visit_points(self) -> np.ndarray:
        """(F, 3) [m] where a visit is made: each flower's top raised by hover_height_m (kept until a
        copy's flowers change; read only)."""
        if getattr(self, "_vp", None) is None:
            self._vp = self.flowers.pos + np.array([0.0, 0.0, self.cfg.hover_height_m])
            self._vp.flags.writeable = False
        return self._vp

    def useful_flowers(self, idx: np.ndarray | None = None) -> np.ndarray:
        """(N, F) True where a visit completed now by vehicle v at flower f would do some good: f is
        not pollinated yet, v is not latched at f (it has just visited it and not left), and v either
        carries pollen of f's species from another flower (a delivery) or none of f's species while
        f has pollen left and v has room (a pickup). idx (N, K) flower indices: only those pairs, (N, K).
        In C++ (cpp/include/fwmav/neighbours.hpp); `_useful_flowers_numpy` is its twin."""
        from .. import _engine
        room = (self.cfg.vehicle_pollen_capacity - self.load.sum(axis=1)) > 1e-12
        return _engine.useful_flowers(None if idx is None else np.asarray(idx, np.int64), self._fbase, self._n_flowers,
                                      self.load, self.load_mixed, self.load_source, self.latched, self.dwell_flower,
                                      room, self.flowers.species, self.flower_pollinated, self.flower_pollen)

    def _useful_flowers_numpy(self, idx: np.ndarray | None = None) -> np.ndarray:
        """(N, F) True where a visit completed now by vehicle v at flower f would do some good: f is
        not pollinated yet, v is not latched at f (it has just visited it and not left), and v either
        carries pollen of f's species from another flower (a delivery) or none of f's species while
        f has pollen left and v has room (a pickup). idx (N, K) flower indices: only those pairs, (N, K).
        The NumPy twin of `useful_flowers` (tests/test_task.py)."""
        fi, fg = self._own_flowers(idx)
        s = self.flowers.species[fg]                                              # (N, K)
        load = np.take_along_axis(self.load, s, 1)
        mixed = np.take_along_axis(self.load_mixed, s, 1)
        source = np.take_along_axis(self.load_source, s, 1)
        foreign = (load > 1e-12) & (mixed | (source != fi))
        room = (self.cfg.vehicle_pollen_capacity - self.load.sum(axis=1)) > 1e-12
        pick = (load <= 1e-12) & (self.flower_pollen[fg] > 1e-12) & room[:, None]
        here = self.latched[:, None] & (self.dwell_flower[:, None] == fi)
        return ~self.flower_pollinated[fg] & ~here & (foreign | pick)

    def _nearest_useful_distance(self, pos, useful) -> np.ndarray:
        """(N,) 3-D distance [m] from each position to the visit point of its nearest useful flower;
        nan where none is useful. In C++ (cpp/include/fwmav/neighbours.hpp), bit for bit as its NumPy
        twin `_nearest_useful_distance_numpy`."""
        from .. import _engine
        return _engine.nearest_useful_distance(np.asarray(pos, float), self.visit_points, self._fbase, self._n_flowers,
                                               np.asarray(useful, bool))

    def _nearest_useful_distance_numpy(self, pos, useful) -> np.ndarray:
        """The NumPy twin of `_nearest_useful_distance` (tests/test_task.py)."""
        vp = self.visit_points
        d = np.linalg.norm(pos[:, None, :] - (vp[None, :, :] if self.copies == 1 else vp[self._own_flowers()[1]]), axis=2)
        out = np.where(useful, d, np.inf).min(axis=1)
        return np.where(np.isfinite(out), out, np.nan)

    def flowers_at(self, pos, mask=None) -> np.ndarray:
        """(N,) index of the flower each vehicle is at (nearest horizontally among those whose visit
        zone contains it; its own copy's index, 0..F-1), -1 for none, where mask is False and at
        non-finite positions."""
        pos = np.asarray(pos, float).reshape(-1, 3)
        at = np.full(len(pos), -1, np.int64)
        ok = np.isfinite(pos).all(axis=1)
        cand_v = np.flatnonzero(ok if mask is None else ok & mask)
        if self.flowers.n == 0 or cand_v.size == 0:
            return at
        from .. import _engine
        # in C++ (cpp/include/fwmav/neighbours.hpp): of each copy's flowers sorted by x, those within
        # the largest zone radius in x; the nearest horizontally (equal distances: lower index first)
        # whose zone holds the vehicle
        order, xs, cut = self._x_index()
        at[cand_v] = _engine.flowers_at(pos[cand_v], None, self.flowers.pos, self.flowers.radius, self._fbase[cand_v],
                                        self._n_flowers, order, xs, cut, self.cfg.hover_height_m,
                                        self.cfg.vertical_tolerance_m)
        return at

    # ------------------------------------------------------------------ one step
    def step(self, pos, vel, T_case, events, dt: float, p_elec=None) -> StepResult:
        """Advances the task by dt [s] given every vehicle's world position (N,3) [m], world velocity
        (N,3) [m/s], case temperatures (N,2) [°C], engine event bits (N,) (fwmav_swarm.EVENT_BITS) and,
        optionally, the electrical power of both motors over the step (N,2) or (N,) [W] (e.g. the
        mean from Swarm.means()); returns this step's rewards and events."""
        N = self._rows          # vehicle rows (n_vehicles x copies)
        pos = np.asarray(pos, float).reshape(N, 3)
        vel = np.asarray(vel, float).reshape(N, 3)
        Tc = np.asarray(T_case, float).reshape(N, -1)
        ev = np.asarray(events).astype(np.int64).reshape(N)
        dt = float(dt)
        terms = {k: np.zeros(N) for k in REWARD_TERMS}
        alive0 = self.alive.copy()
        speed = np.linalg.norm(vel, axis=1)
        # --- approach (shaping): progress towards the nearest useful flower, judged with the flowers
        # that were useful at the start of the step, so completing a visit costs nothing; computed
        # only when its weight is non-zero
        if self.cfg.reward.approach != 0.0 and self.flowers.n:
            ok = self._approach_ok[self._vcopy]                    # the copy has positions of its last step
            if ok.any():
                U = self.useful_flowers()
                gain = self._nearest_useful_distance(self._approach_pos, U) - self._nearest_useful_distance(pos, U)
                land_c = self.cfg.reward.approach_land_above_c
                if land_c is not None:    # hot vehicles: progress is height lost towards the ground
                    hot = Tc.max(axis=1) >= land_c
                    above = lambda p: np.maximum(p[:, 2] - self.rest_height_m, 0.0)   # noqa: E731
                    gain = np.where(hot, above(self._approach_pos) - above(pos), gain)
                rest_c = self.cfg.reward.approach_rest_above_c
                if rest_c is not None:    # warm vehicles resting at the step's start: nothing for taking off
                    resting = (self.status == Status.ON_GROUND) | (self.status == Status.ON_HIVE)
                    gain = np.where(resting & (Tc.max(axis=1) >= rest_c), 0.0, gain)
                terms["approach"] = np.where(alive0 & ok & np.isfinite(gain), gain, 0.0)
            self._approach_pos[:] = pos
            self._approach_ok[:] = True
        self.time += dt
        self.n_steps += 1
        t_vehicle = self.time if self.copies == 1 else self.time[self._vcopy]

        # --- energy and temperatures (live vehicles: the thermal model runs while landed)
        if p_elec is not None:
            pe = np.asarray(p_elec, float).reshape(N, -1).sum(axis=1)
            e = np.where(alive0, pe * dt, 0.0)
            self.energy_j += e
            terms["energy"] = e
        tmax = Tc.max(axis=1)
        self.peak_case_c[:] = np.where(alive0, np.maximum(self.peak_case_c, tmax), self.peak_case_c)
        over = np.where(alive0, np.maximum(0.0, tmax - self.cfg.reward.thermal_soft_c) * dt, 0.0)
        self.thermal_ks += over
        terms["thermal"] = over
        terms["alive"] = np.where(alive0, dt, 0.0)
        # horizontal distance of every vehicle to every hive's centre (N, hives): the pads, the hover
        # term and the geofence
        d_hive = np.hypot(pos[:, None, 0] - self.hives_xy[None, :, 0], pos[:, None, 1] - self.hives_xy[None, :, 1]) \
            if len(self.hives_xy) else None
        # --- hover (shaping): closeness to the point hover_point_height_m above the nearest hive's centre;
        # computed only when its weight is non-zero
        if self.cfg.reward.hover != 0.0 and d_hive is not None:
            dist = np.hypot(d_hive.min(axis=1), pos[:, 2] - self.cfg.hover_point_height_m)
            close = np.clip(1.0 - dist / self.cfg.hover_point_radius_m, 0.0, 1.0)
            terms["hover"] = np.where(alive0 & np.isfinite(close), close * dt, 0.0)

        # --- collisions between live vehicles (bounding spheres)
        idx_alive = np.flatnonzero(alive0)
        new_pairs = np.zeros((0, 2), np.int64)
        if idx_alive.size > 1:
            from .. import _engine
            d = 2.0 * self.collision_radius_m      # every pair of its live vehicles within one copy (C++)
            pairs = _engine.close_pairs(pos[idx_alive], self._vcopy[idx_alive], d * d)
            pairs = idx_alive[pairs] if len(pairs) else np.zeros((0, 2), np.int64)
            keys = pairs[:, 0] * N + pairs[:, 1] if len(pairs) else np.zeros(0, np.int64)
            is_new = ~np.isin(keys, self._contacts)
            new_pairs = pairs[is_new]
            self._contacts = keys
        else:
            self._contacts = np.zeros(0, np.int64)
        if len(new_pairs):
            hits = np.bincount(new_pairs.ravel(), minlength=N)
            self.collisions += hits
            if self.copies == 1:
                self.collisions_total += len(new_pairs)
            else:
                np.add.at(self.collisions_total, self._vcopy[new_pairs[:, 0]], 1)
            terms["collision"] = hits.astype(float)

        # --- terminations
        diverged = alive0 & ((ev & EVENT_BITS["diverged"]) != 0)
        impact = (pos[:, 2] <= self.rest_height_m + 0.01) & (-vel[:, 2] > self.impact_speed_mps)
        crashed = alive0 & ~diverged & (((ev & EVENT_BITS["crashed"]) != 0) | impact)
        fence = np.zeros(N, bool)       # the training geofence (off by default): leaving it counts as a crash
        if self.cfg.geofence_height_m is not None:
            fence |= ~(pos[:, 2] <= self.cfg.geofence_height_m)
        if self.cfg.geofence_radius_m is not None and d_hive is not None:
            fence |= ~(d_hive.min(axis=1) <= self.cfg.geofence_radius_m)
        crashed |= alive0 & ~diverged & fence
        if self.cfg.collision_ends_vehicle and len(new_pairs):
            crashed |= alive0 & ~diverged & (np.bincount(new_pairs.ravel(), minlength=N) > 0)
        burnt = tmax >= self.burnout_case_c
        if self.cfg.burnout_on_winding_limit:
            burnt |= (ev & EVENT_BITS["winding_limit"]) != 0
        burnt &= alive0 & ~diverged & ~crashed
        self.status[diverged] = Status.DIVERGED
        self.status[crashed] = Status.CRASHED
        self.status[burnt] = Status.BURNT_OUT
        ended = diverged | crashed | burnt
        self.ended_at[ended] = t_vehicle if self.copies == 1 else t_vehicle[ended]
        terms["crash"] = (diverged | crashed).astype(float)
        terms["burnout"] = burnt.astype(float)
        alive = alive0 & ~ended

        # --- resting on a hive or on the ground
        resting = ((ev & EVENT_BITS["landed"]) != 0) | (
            (pos[:, 2] <= self.rest_height_m + 0.03) & (speed < self.cfg.landed_speed_mps))
        if d_hive is not None:
            on_pad = np.any(d_hive <= self.hives_radius[None, :], axis=1)
        else:
            on_pad = np.zeros(N, bool)
        st = np.where(resting, np.where(on_pad, int(Status.ON_HIVE), int(Status.ON_GROUND)), int(Status.AIRBORNE))
        self.status[alive] = st[alive]
        self.time_on_hive_s += np.where(alive & (st == Status.ON_HIVE), dt, 0.0)

        # --- which flower each live airborne vehicle is at
        at = self.flowers_at(pos, alive & (st == Status.AIRBORNE))

        # --- dwell timers
        slow = speed <= self.cfg.visit_speed_max_mps
        same = (at >= 0) & (at == self.dwell_flower)
        changed = at != self.dwell_flower
        self.latched[changed] = False
        self.dwell_flower[:] = at
        self.dwell_time[:] = np.where((at >= 0) & slow, np.where(same, self.dwell_time, 0.0) + dt, 0.0)
        dwell_need = np.full(N, np.inf)
        at_g = at + self._fbase                                  # its index into `flowers` (at >= 0)
        dwell_need[at >= 0] = self.flowers.dwell[at_g[at >= 0]]
        done = (at >= 0) & ~self.latched & slow & (self.dwell_time >= dwell_need - 1e-9)
        self.latched |= done
        visit_of = np.where(done, at, -1)
        newly_pollinated = np.zeros(0, np.int64)

        vi = np.flatnonzero(done)
        if vi.size:
            fj, fg = at[vi], at_g[vi]         # the flower: the copy's index, the index into the flower arrays
            order = np.lexsort((vi, fg))  # group by flower, then vehicle index
            vi, fj, fg = vi[order], fj[order], fg[order]
            s = self.flowers.species[fg]
            np.add.at(self.flower_visits, fg, 1)
            self.visits[vi] += 1
            terms["visit"][vi] = 1.0
            # delivery of foreign same-species pollen
            foreign = (self.load[vi, s] > 0) & (self.load_mixed[vi, s] | (self.load_source[vi, s] != fj))
            give = np.where(foreign, np.minimum(self.cfg.deliver_units, self.load[vi, s]), 0.0)
            before = self.flower_received[fg] + _group_cumsum_before(fg, give)
            useful = np.where(before < self.flowers.needed[fg], give, 0.0)   # reward only until pollinated
            crosses = (give > 0) & (before < self.flowers.needed[fg]) & (before + give >= self.flowers.needed[fg] - 1e-12)
            np.add.at(self.flower_received, fg, give)
            self.load[vi, s] -= give
            self.deliveries[vi] += give
            terms["delivery"][vi] = useful
            if np.any(crosses):
                pv, pf = vi[crosses], fg[crosses]
                self.flower_pollinated[pf] = True
                self.flower_pollinated_at[pf] = self.time if self.copies == 1 else self.time[self._fcopy[pf]]
                self.pollinations[pv] += 1
                terms["pollination"][pv] = 1.0
                newly_pollinated = pf
            # pickup of this flower's pollen (shared fairly in vehicle order when several finish at once)
            free = np.maximum(0.0, self.cfg.vehicle_pollen_capacity - self.load[vi].sum(axis=1))
            want = np.minimum(self.cfg.pickup_units, free)
            prior = _group_cumsum_before(fg, want)
            got = np.clip(self.flower_pollen[fg] - prior, 0.0, want)
            np.subtract.at(self.flower_pollen, fg, got)
            had = self.load[vi, s] > 1e-12
            picked = got > 0
            self.load_mixed[vi, s] = np.where(picked & had & (self.load_source[vi, s] != fj), True,
                                              np.where(picked & ~had, False, self.load_mixed[vi, s]))
            self.load_source[vi, s] = np.where(picked & ~had, fj, self.load_source[vi, s])
            self.load[vi, s] += got
            terms["pickup"][vi] = got

        w = self.cfg.reward
        reward = sum(getattr(w, k) * terms[k] for k in REWARD_TERMS)
        reward = np.where(alive0, reward, 0.0)
        self.reward_total += reward
        return StepResult(reward=reward, terms=terms, terminated=ended, visits=visit_of, pollinated=newly_pollinated)


def _group_cumsum_before(groups: np.ndarray, x: np.ndarray) -> np.ndarray:
    """For x sorted by group: the sum of x over the earlier members of the same group."""
    if x.size == 0:
        return x
    cs = np.cumsum(x) - x
    start = np.r_[True, groups[1:] != groups[:-1]]
    base = np.maximum.accumulate(np.where(start, np.arange(len(x)), 0))
    return cs - cs[base]
