"""Scenario files: one YAML file per pollination scenario, validated into typed, frozen dataclasses.

    from fwmav_swarm.scenario import load_scenario
    scn = load_scenario("pollination", {"simulation.seed": 3, "duration": 60})
    scn.swarm.n_vehicles, scn.simulation.substeps, scn.world.wind.gusts.rate_hz

Every key has a unit (in its name: `_m`, `_s`, `_hz`, `_c`, `_mps`, ... or stated in `docs/scenarios.md`)
and a default; `docs/scenarios.md` lists them all (generated from this schema by `schema_rows()`).
Unknown keys, wrong types and out-of-range values raise `ScenarioError`, naming the file, the dotted
key path and what is allowed; all errors of a file are reported together, and nothing is returned
(or applied) unless the whole file is valid. Overrides (`load_scenario(..., overrides)`) are dotted
key paths validated exactly like the file; strings given for non-string keys are parsed as YAML
(`"60"` -> 60), so CLI values can be passed through unchanged.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import re
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

PACKAGE_SCENARIOS = Path(__file__).resolve().parent / "scenarios"          # installed by CMake (pip install .)
REPO_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"         # source tree
DEFAULT_SCENARIO = "pollination"

# short override names (CLI style) -> dotted key paths
OVERRIDE_ALIASES = {
    "seed": "simulation.seed",
    "duration": "simulation.duration_s",
    "duration_s": "simulation.duration_s",
    "out": "output.out_dir",
    "out_dir": "output.out_dir",
    "n_vehicles": "swarm.n_vehicles",
}


def parse_override(text: str) -> tuple[str, str]:
    """'dotted.key=value' -> (key, value string), as `--set` takes it (the value is parsed as YAML by
    load_scenario). Raises ValueError naming the expected form."""
    key, sep, val = str(text).partition("=")
    if not sep or not key.strip():
        raise ValueError(f"expected KEY=VALUE (a dotted scenario key, e.g. swarm.n_vehicles=4), got {text!r}")
    return key.strip(), val


class ScenarioError(ValueError):
    """A scenario file (or override) is missing, malformed, or holds a disallowed value.

    `file`: the scenario file; `errors`: list of (dotted key path, message)."""

    def __init__(self, file: str, errors: list[tuple[str, str]]):
        self.file = str(file)
        self.errors = list(errors)
        lines = [f"{self.file}: {k}: {m}" if k else f"{self.file}: {m}" for k, m in self.errors]
        super().__init__("\n".join(lines) if len(lines) != 1 else lines[0])


# ---------------------------------------------------------------------------------------------------- schema
def _f(default: Any = dataclasses.MISSING, unit: str = "-", doc: str = "", lo: float | None = None,
       hi: float | None = None, choices: tuple | None = None, lo_open: bool = False, factory=None,
       pattern: str | None = None):
    """A schema field: default, unit, one-line doc, allowed range [lo, hi] (or (lo, hi] with lo_open),
    allowed choices (strings) or a regex pattern for strings."""
    md = {"unit": unit, "doc": doc, "lo": lo, "hi": hi, "choices": choices, "lo_open": lo_open, "pattern": pattern}
    if factory is not None:
        return field(default_factory=factory, metadata=md)
    return field(default=default, metadata=md)


FreeForm = dict  # marker: a mapping of identifier -> bool | int | float | str | list of numbers
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_POLICY_REF = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


# ---- world
@dataclass(frozen=True)
class Ground:
    crash_speed_mps: float | None = _f(None, "m/s", "ground impact speed that ends a vehicle (crashed); null = the vehicle file's ground.crash_speed (1 m/s)", 0.05, 20.0)
    friction: float | None = _f(None, "-", "Coulomb friction coefficient of the ground and the pads; null = the vehicle file's ground.friction", 0.0, 2.0)


@dataclass(frozen=True)
class Gusts:
    enabled: bool = _f(False, "-", "discrete 1-cosine gusts on top of the steady wind")
    rate_hz: float = _f(0.1, "1/s", "mean number of gusts per second (Poisson arrivals)", 0.0, 10.0)
    speed_mps: float = _f(0.5, "m/s", "peak gust speed; each gust's peak is drawn uniformly in [0.5, 1] x this", 0.0, 10.0)
    duration_s: float = _f(2.0, "s", "length of one 1-cosine gust", 0.05, 60.0)
    direction_deg: float | None = _f(None, "deg", "mean gust heading in the field frame (0 = +x, 90 = +y); null = the steady wind's heading (or +x without steady wind)", -360.0, 360.0)
    direction_spread_deg: float = _f(30.0, "deg", "gust heading drawn uniformly within +- this of the mean", 0.0, 180.0)
    vertical_fraction: float = _f(0.1, "-", "vertical gust component as a fraction of the horizontal (random sign)", 0.0, 1.0)


@dataclass(frozen=True)
class Turbulence:
    enabled: bool = _f(False, "-", "random-Fourier-mode turbulence field on top of the steady wind")
    intensity_mps: float = _f(0.1, "m/s", "RMS of each wind component", 0.0, 5.0)
    length_scale_m: float = _f(2.0, "m", "spatial correlation length (mean wavelength / 2 pi)", 0.05, 1000.0)
    time_scale_s: float = _f(3.0, "s", "temporal correlation time of the eddies (besides advection by the steady wind)", 0.05, 1000.0)
    n_modes: int = _f(32, "-", "number of Fourier modes", 1, 512)


@dataclass(frozen=True)
class Wind:
    steady_mps: tuple[float, float, float] = _f((0.0, 0.0, 0.0), "m/s", "steady wind vector, field frame (x, y, z up)", -10.0, 10.0)
    gusts: Gusts = _f(factory=Gusts, doc="discrete gusts (see 'Wind model')")
    turbulence: Turbulence = _f(factory=Turbulence, doc="turbulence (see 'Wind model')")


@dataclass(frozen=True)
class World:
    field_size_m: tuple[float, float] = _f((20.0, 20.0), "m", "field extent: x in [0, X], y in [0, Y]; the ground is the plane z = 0", 1.0, 10000.0)
    air_density_kg_m3: float = _f(1.2, "kg/m^3", "air density (replaces the vehicle file's environment.air_density)", 0.5, 1.5)
    ambient_temperature_c: float = _f(25.0, "°C", "ambient temperature of the thermal model", -20.0, 50.0)
    ground: Ground = _f(factory=Ground, doc="ground contact")
    wind: Wind = _f(factory=Wind, doc="wind")


# ---- flowers
@dataclass(frozen=True)
class Species:
    name: str = _f("flower", "-", "species name (referenced by flowers and patches)", pattern=r"^[A-Za-z_][\w\-]*$")
    radius_m: float = _f(0.1, "m", "visit radius: horizontal distance from the flower within which a visit counts", 0.01, 5.0)
    dwell_s: float = _f(2.0, "s", "how long a vehicle must stay within the radius, slowly enough, for a visit", 0.0, 600.0)
    pollen_capacity: float = _f(3.0, "pollen units", "pollen a flower of this species can give away in total", 0.0, 1.0e6)
    pollen_needed: float = _f(1.0, "pollen units", "pollen of its species from other flowers that pollinates a flower", 0.0, 1.0e6, lo_open=True)


@dataclass(frozen=True)
class FlowerSpec:
    position_m: tuple[float, float] = _f((0.0, 0.0), "m", "flower position x, y", -1.0e5, 1.0e5)
    height_m: float = _f(0.5, "m", "height of the flower above the ground", 0.0, 50.0)
    species: str | None = _f(None, "-", "species name; null = the first species")


@dataclass(frozen=True)
class Patch:
    shape: str = _f("disc", "-", "disc: count flowers uniformly in a disc; rect: in a rectangle; rows: rows of plants (trees) each carrying flowers_per_plant flowers in its canopy", choices=("disc", "rect", "rows"))
    center_m: tuple[float, float] = _f((10.0, 10.0), "m", "patch centre x, y", -1.0e5, 1.0e5)
    radius_m: float = _f(2.0, "m", "disc radius", 0.0, 1.0e4)
    size_m: tuple[float, float] = _f((4.0, 4.0), "m", "rect: width along x, depth along y (before rotation)", 0.0, 1.0e4)
    angle_deg: float = _f(0.0, "deg", "rotation of rect / row direction about z (0 = rows along +x)", -360.0, 360.0)
    count: int = _f(0, "-", "number of flowers (disc, rect; must be >= 1 there); rows: must stay 0", 0, 100000)
    n_rows: int = _f(1, "-", "rows: number of rows", 1, 1000)
    row_spacing_m: float = _f(4.0, "m", "rows: distance between rows", 0.1, 1000.0)
    plants_per_row: int = _f(5, "-", "rows: plants (trees) per row", 1, 10000)
    plant_spacing_m: float = _f(2.0, "m", "rows: distance between plants along a row", 0.1, 1000.0)
    flowers_per_plant: int = _f(4, "-", "rows: flowers per plant", 1, 10000)
    canopy_radius_m: float = _f(0.6, "m", "rows: flowers lie uniformly within this horizontal radius of their plant", 0.0, 100.0)
    height_m: tuple[float, float] = _f((0.3, 0.6), "m", "flower heights drawn uniformly in [min, max]", 0.0, 50.0)
    species: tuple[str, ...] = _f((), "-", "species present; empty = all species")
    fractions: tuple[float, ...] = _f((), "-", "probability of each listed species (normalised); empty = equal; rows: ignored when species_by_row", 0.0, 1.0e6)
    species_by_row: bool = _f(False, "-", "rows: each row is one species, cycling through `species` (orchards interplant pollinizer rows)")
    min_spacing_m: float = _f(0.0, "m", "minimum horizontal distance between flowers of this patch (rejection sampling)", 0.0, 100.0)


def _default_species() -> tuple[Species, ...]:
    return (Species(name="clover"), Species(name="vetch"))


@dataclass(frozen=True)
class Flowers:
    species: tuple[Species, ...] = _f(factory=_default_species, doc="flower species (at least one)")
    explicit: tuple[FlowerSpec, ...] = _f((), doc="flowers placed one by one")
    patches: tuple[Patch, ...] = _f((), doc="generated patches (seeded by simulation.seed)")


# ---- hives
@dataclass(frozen=True)
class Hive:
    name: str = _f("hive", "-", "name")
    position_m: tuple[float, float] = _f((10.0, 10.0), "m", "pad centre x, y (pads lie on the ground, z = 0)", -1.0e5, 1.0e5)
    radius_m: float = _f(1.0, "m", "pad radius: a vehicle resting within it is landed on the hive (cooling)", 0.1, 100.0)


def _default_hives() -> tuple[Hive, ...]:
    return (Hive(),)


# ---- swarm
@dataclass(frozen=True)
class Variation:
    enabled: bool = _f(True, "-", "vehicle-to-vehicle motor variation (sec. 3.2.1 spreads of the vehicle file)")
    seed: int | None = _f(None, "-", "seed of the variation draws; null = simulation.seed", 0, 2**32 - 1)


@dataclass(frozen=True)
class Placement:
    mode: str = _f("hive", "-", "hive: hexagonal spots on the hive pads (round robin over hives); grid: square grid around center_m; random: uniform in the field; explicit: positions_m", choices=("hive", "grid", "random", "explicit"))
    spacing_m: float = _f(0.3, "m", "distance between neighbouring start spots (hive, grid) / minimum distance (random); >= 2 x task.collision_radius_m", 0.05, 100.0)
    center_m: tuple[float, float] | None = _f(None, "m", "grid centre; null = the first hive", -1.0e5, 1.0e5)
    height_m: float | None = _f(None, "m", "start height of the CoM; null = resting on the ground (CoM height from the vehicle's contact points)", 0.0, 100.0)
    positions_m: tuple[tuple[float, float, float], ...] = _f((), "m", "explicit: one x, y, z per vehicle", -1.0e5, 1.0e5)


@dataclass(frozen=True)
class SwarmCfg:
    n_vehicles: int = _f(20, "-", "number of vehicles", 1, 10000)
    vehicle: str = _f("thesis_3g2", "-", "vehicle parameter file: a shipped name (fwmav-swarm vehicle) or a path (relative to the scenario file)")
    heatsink: bool = _f(False, "-", "fit the 0.97 g heatsink (sec. 3.6.5: doubles the case heat capacity)")
    variation: Variation = _f(factory=Variation, doc="vehicle-to-vehicle variation")
    placement: Placement = _f(factory=Placement, doc="initial placement")


# ---- control
@dataclass(frozen=True)
class Allocator:
    return_case_c: float = _f(65.0, "°C", "baseline policy: fly back to the hive when the hotter motor case reaches this", 30.0, 120.0)
    resume_case_c: float = _f(40.0, "°C", "baseline policy: take off again once both cases have cooled to this", 20.0, 120.0)
    cruise_height_m: float | None = _f(None, "m", "transit height; null = highest flower + task.hover_height_m + 0.3 m", 0.1, 50.0)
    cruise_speed_mps: float = _f(0.4, "m/s", "transit speed of the waypoint set point", 0.01, 3.0)


@dataclass(frozen=True)
class Control:
    policy: str = _f("baseline", "-", "baseline (thermal-aware allocator), hover (take off and hold above the start spot at allocator.cruise_height_m), none (motors off), or 'module:callable' (a policy reference)")
    action_mode: str = _f("waypoint", "-", "environment actions: waypoint (target position for the PID stack), wrench (F_z, tau_x, tau_y), drive (V_pp, V_b per wing)", choices=("waypoint", "wrench", "drive"))
    pid: FreeForm = _f(factory=dict, doc="PID gains overriding the controller's defaults (names and SI units of fwmav_swarm.control.Gains); empty = defaults")
    sensing: FreeForm = _f(factory=dict, doc="sensing parameters overriding the defaults by name: mocap_<field of fwmav_swarm.sensing.MocapConfig>, imu_<field of ImuConfig> (SI); empty = defaults")
    allocator: Allocator = _f(factory=Allocator, doc="baseline policy parameters")


# ---- simulation
@dataclass(frozen=True)
class Simulation:
    dt_s: float = _f(2.0e-4, "s", "engine substep (ignored when substeps is set)", 1.0e-5, 2.0e-3)
    substeps: int | None = _f(None, "-", "substeps per control period; null = round(1 / (control_rate_hz dt_s)); when set, dt = 1 / (control_rate_hz substeps)", 1, 100000)
    control_rate_hz: float = _f(23.0, "Hz", "control updates per second (default one per 23 Hz wing beat, sec. 6.3)", 1.0, 1000.0)
    duration_s: float = _f(300.0, "s", "simulated time", 0.0, 1.0e6)
    seed: int = _f(0, "-", "master seed: flower field, placement, wind, sensor noise, variation (unless swarm.variation.seed)", 0, 2**32 - 1)
    threads: int = _f(0, "-", "engine threads (0 = all cores)", 0, 1024)


# ---- task
@dataclass(frozen=True)
class Reward:
    pollination: float = _f(10.0, "reward / flower", "to the vehicle whose delivery pollinates a flower", -1e6, 1e6)
    delivery: float = _f(1.0, "reward / pollen unit", "per unit of same-species pollen from another flower delivered", -1e6, 1e6)
    pickup: float = _f(0.2, "reward / pollen unit", "per unit of pollen picked up", -1e6, 1e6)
    visit: float = _f(0.1, "reward / visit", "per completed visit (dwell done)", -1e6, 1e6)
    collision: float = _f(-1.0, "reward / collision", "per new vehicle-vehicle contact, to both vehicles", -1e6, 1e6)
    crash: float = _f(-10.0, "reward", "once, when the vehicle crashes (or diverges)", -1e6, 1e6)
    burnout: float = _f(-10.0, "reward", "once, when a motor exceeds its thermal limit", -1e6, 1e6)
    energy: float = _f(-0.01, "reward / J", "per joule of electrical energy drawn by both motors", -1e6, 1e6)
    thermal: float = _f(-0.01, "reward / (K s)", "per kelvin the hotter case is above thermal_soft_c, per second", -1e6, 1e6)
    thermal_soft_c: float = _f(70.0, "°C", "case temperature above which the thermal term applies", 0.0, 200.0)
    alive: float = _f(0.0, "reward / s", "per second while the vehicle is in the game", -1e6, 1e6)


@dataclass(frozen=True)
class Task:
    hover_height_m: float = _f(0.2, "m", "CoM height above a flower's top at which a visit is made (the bottom damper corners are 0.15 m below the CoM)", 0.0, 5.0)
    vertical_tolerance_m: float = _f(0.15, "m", "allowed |z - (flower height + hover_height_m)| during a visit", 0.01, 5.0)
    visit_speed_max_mps: float = _f(0.15, "m/s", "a visit only accumulates dwell time while the vehicle's speed is below this", 0.0, 5.0, lo_open=True)
    vehicle_pollen_capacity: float = _f(4.0, "pollen units", "pollen a vehicle can carry (all species together)", 0.0, 1.0e6)
    pickup_units: float = _f(1.0, "pollen units", "pollen picked up per visit (limited by the flower's remaining pollen and the free capacity)", 0.0, 1.0e6)
    deliver_units: float = _f(1.0, "pollen units", "same-species pollen from other flowers delivered per visit", 0.0, 1.0e6)
    collision_radius_m: float | None = _f(None, "m", "bounding-sphere radius for vehicle-vehicle collisions; null = half the wing span (wing offset + length = 0.105 m)", 0.01, 2.0)
    collision_ends_vehicle: bool = _f(False, "-", "a collision also ends both vehicles (crashed); the engine has no vehicle-vehicle contact physics")
    impact_speed_mps: float | None = _f(None, "m/s", "downward speed at ground contact that counts as a crash; null = world.ground.crash_speed_mps", 0.05, 20.0)
    burnout_case_c: float | None = _f(None, "°C", "case temperature that burns a motor out and ends the vehicle; null = the vehicle file's thermal.case_limit (80 °C)", 30.0, 200.0)
    burnout_on_winding_limit: bool = _f(True, "-", "the engine's winding_limit event (105 °C) also burns the vehicle out")
    landed_speed_mps: float = _f(0.05, "m/s", "a vehicle on a hive pad below this speed (or with the engine's landed event) is landed", 0.0, 5.0)
    reward: Reward = _f(factory=Reward, doc="reward terms (sign included)")


# ---- output
@dataclass(frozen=True)
class Output:
    out_dir: str | None = _f(None, "-", "output directory; null = runs/<scenario>-<UTC timestamp>")
    record: bool = _f(True, "-", "write recording.h5")
    recording_rate_hz: float = _f(10.0, "Hz", "recording rate; rounded to a whole number of control periods (<= simulation.control_rate_hz)", 0.01, 1000.0)
    format: str = _f("hdf5", "-", "recording format", choices=("hdf5",))
    compression: str = _f("gzip", "-", "dataset compression", choices=("gzip", "lzf", "none"))
    record_wings: bool = _f(True, "-", "also record wing angles and rates")
    summary: bool = _f(True, "-", "write summary.json")
    plots: bool = _f(True, "-", "write trajectories.png and temperatures.png")
    progress: bool = _f(True, "-", "show a progress bar")


# ---- PettingZoo environment (fwmav_swarm.envs.pollination_v0, docs/env.md)
@dataclass(frozen=True)
class EnvCfg:
    k_flowers: int = _f(5, "-", "observations: the K nearest flowers (relative position, species, state); fewer flowers are zero-padded with present = 0", 0, 256)
    k_vehicles: int = _f(3, "-", "observations: the K nearest other live vehicles (relative sensed position and velocity); zero-padded with present = 0", 0, 256)
    max_cycles: int | None = _f(None, "-", "environment steps (control periods) before truncation; null = simulation.duration_s / control period", 1, 10**9)
    waypoint_z_m: tuple[float, float] = _f((0.0, 2.0), "m", "waypoint mode: action z in [-1, 1] maps linearly onto this height range (x, y onto the field); a target below the touchdown height (resting CoM height + 0.02 m = 0.17 m for the thesis vehicle) lands the vehicle", 0.0, 100.0)
    waypoint_speed_mps: float = _f(0.5, "m/s", "waypoint mode: the PID set point moves towards the target at most this fast", 0.01, 5.0)
    wrench_fz_fraction: float = _f(0.5, "-", "wrench mode: F_z = weight x (1 + a_0 x this)", 0.0, 2.0)
    wrench_torque_nm: float = _f(4.0e-4, "N m", "wrench mode: tau_x, tau_y = a_1, a_2 x this", 0.0, 1.0e-2, lo_open=True)
    drive_vpp_span_v: float = _f(1.0, "V", "drive mode: V_pp per wing = the vehicle's calibrated trim + a x this (clipped to [0, 10] V)", 0.0, 10.0, lo_open=True)
    drive_vb_span_v: float = _f(0.3, "V", "drive mode: V_b per wing = 2.5 V + a x this", 0.0, 2.5, lo_open=True)


@dataclass(frozen=True)
class Scenario:
    name: str = _f("scenario", "-", "scenario name; default: the file name without .yaml")
    description: str = _f("", "-", "free text")
    world: World = _f(factory=World, doc="the field, air and wind")
    flowers: Flowers = _f(factory=Flowers, doc="flower species, explicit flowers and patches")
    hives: tuple[Hive, ...] = _f(factory=_default_hives, doc="hives / landing pads (at least one)")
    swarm: SwarmCfg = _f(factory=SwarmCfg, doc="the vehicles")
    control: Control = _f(factory=Control, doc="controllers and policy")
    simulation: Simulation = _f(factory=Simulation, doc="time stepping")
    task: Task = _f(factory=Task, doc="task rules and reward terms")
    output: Output = _f(factory=Output, doc="output and recording")
    env: EnvCfg = _f(factory=EnvCfg, doc="PettingZoo environment: observation sizes, action scaling, truncation (docs/env.md)")
    # filled by the loader, not keys of the file
    source_path: str = field(default="", metadata={"internal": True})
    source_text: str = field(default="", metadata={"internal": True})
    vehicle_path: str = field(default="", metadata={"internal": True})

    # ------------------------------------------------------------ derived quantities
    @property
    def substeps(self) -> int:
        s = self.simulation
        return int(s.substeps) if s.substeps is not None else max(1, int(round(1.0 / (s.control_rate_hz * s.dt_s))))

    @property
    def dt(self) -> float:
        """Engine substep [s]."""
        s = self.simulation
        return 1.0 / (s.control_rate_hz * s.substeps) if s.substeps is not None else s.dt_s

    @property
    def control_dt(self) -> float:
        """Control period actually used [s] = substeps x dt."""
        return self.substeps * self.dt

    @property
    def n_control_steps(self) -> int:
        return int(round(self.simulation.duration_s / self.control_dt))

    @property
    def record_every(self) -> int:
        """Control periods between two recorded frames."""
        return max(1, int(round(1.0 / (self.output.recording_rate_hz * self.control_dt))))

    @property
    def variation_seed(self) -> int | None:
        v = self.swarm.variation
        if not v.enabled:
            return None
        return int(v.seed) if v.seed is not None else int(self.simulation.seed)

    def to_dict(self) -> dict:
        """The complete scenario with every default filled in (plain YAML types; loads back identically)."""
        return _to_plain(self)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def load_vehicle(self):
        """The vehicle of this scenario with the world's air, ambient temperature and ground and the
        heatsink choice applied."""
        from .vehicle import Vehicle
        v = Vehicle.load(self.vehicle_path or self.swarm.vehicle).copy()
        v.p["environment"]["air_density"] = self.world.air_density_kg_m3
        v.p["environment"]["ambient_temperature"] = self.world.ambient_temperature_c
        v.p["thermal"]["heatsink"] = bool(self.swarm.heatsink)
        crash = self.task.impact_speed_mps if self.task.impact_speed_mps is not None else self.world.ground.crash_speed_mps
        if crash is not None:  # the engine's `crashed` event then uses the task's impact speed
            v.p["ground"]["crash_speed"] = crash
        if self.world.ground.friction is not None:
            v.p["ground"]["friction"] = self.world.ground.friction
        v.validate()
        return v


def controller_config(scn: Scenario):
    """(Gains, MocapConfig, ImuConfig) of fwmav_swarm.control / fwmav_swarm.sensing with the scenario's
    `control.pid` and `control.sensing` applied by name: `control.pid.<field of Gains>`,
    `control.sensing.mocap_<field of MocapConfig>`, `control.sensing.imu_<field of ImuConfig>`.
    Unknown names raise ScenarioError listing the allowed ones (imported lazily: the controllers
    are a separate module)."""
    from .control import Gains
    from .sensing import ImuConfig, MocapConfig

    errors = []

    def apply(cls, values: dict, key: str, prefix: str = ""):
        names = [f.name for f in dataclasses.fields(cls)]
        kw = {}
        for k, v in values.items():
            if prefix and not k.startswith(prefix):
                continue
            n = k[len(prefix):]
            if n not in names:
                errors.append((f"{key}.{k}", f"unknown name; allowed: {', '.join(prefix + x for x in names)}"))
            else:
                kw[n] = v
        try:
            return cls(**kw)
        except (TypeError, ValueError) as e:
            errors.append((key, str(e)))
            return cls()

    gains = apply(Gains, scn.control.pid, "control.pid")
    mocap = apply(MocapConfig, scn.control.sensing, "control.sensing", "mocap_")
    imu = apply(ImuConfig, scn.control.sensing, "control.sensing", "imu_")
    for k in scn.control.sensing:
        if not (k.startswith("mocap_") or k.startswith("imu_")):
            errors.append((f"control.sensing.{k}", "sensing names start with mocap_ or imu_ (fields of "
                                                   "fwmav_swarm.sensing.MocapConfig / ImuConfig)"))
    if errors:
        raise ScenarioError(scn.source_path, errors)
    return gains, mocap, imu


def _to_plain(obj):
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.metadata.get("internal")}
    if isinstance(obj, tuple):
        return [_to_plain(x) for x in obj]
    if isinstance(obj, dict):
        return {k: _to_plain(v) for k, v in obj.items()}
    return obj


# ---------------------------------------------------------------------------------------------------- validation
class _OverrideStr(str):
    """A string that came from an override: parsed as YAML when the key is not a string."""


class _Ctx:
    def __init__(self):
        self.errors: list[tuple[str, str]] = []

    def err(self, key: str, msg: str) -> None:
        self.errors.append((key, msg))


_BAD = object()
_HINTS: dict[type, dict] = {}


def _hints(cls) -> dict:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _type_name(tp) -> str:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is FreeForm:
        return "mapping of name -> number | bool | string | list of numbers"
    if dataclasses.is_dataclass(tp):
        return "mapping"
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        return " | ".join(_type_name(a) for a in inner) + " | null"
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {_type_name(args[0])}"
        return f"list of {len(args)} {_type_name(args[0])}"
    return {bool: "true | false", int: "integer", float: "number", str: "string"}.get(tp, str(tp))


def _range_text(md: dict) -> str:
    lo, hi = md.get("lo"), md.get("hi")
    if md.get("choices"):
        return "one of " + ", ".join(map(str, md["choices"]))
    if lo is None and hi is None:
        return ""
    lb = "(" if md.get("lo_open") else "["
    fmt = lambda x: f"{x:g}" if isinstance(x, float) else str(x)  # noqa: E731
    return f"{lb}{fmt(lo)}, {fmt(hi)}]"


def _check_range(x, md: dict, key: str, ctx: _Ctx) -> bool:
    lo, hi = md.get("lo"), md.get("hi")
    if lo is not None and (x < lo or (md.get("lo_open") and x == lo)):
        ctx.err(key, f"{x!r} is out of range; allowed: {_range_text(md)}")
        return False
    if hi is not None and x > hi:
        ctx.err(key, f"{x!r} is out of range; allowed: {_range_text(md)}")
        return False
    return True


def _convert(tp, value, key: str, md: dict, ctx: _Ctx):
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if isinstance(value, _OverrideStr) and tp is not str and not (origin in (typing.Union, types.UnionType) and str in args):
        try:
            value = yaml.safe_load(str(value))
        except yaml.YAMLError:
            pass
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        if value is None:
            return None
        return _convert(inner[0], value, key, md, ctx)
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, key, ctx)
    if tp is FreeForm:
        return _free_form(value, key, ctx)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            ctx.err(key, f"expected {_type_name(tp)}, got {_show(value)}")
            return _BAD
        if not (len(args) == 2 and args[1] is Ellipsis) and len(value) != len(args):
            ctx.err(key, f"expected {_type_name(tp)}, got {len(value)} item(s)")
            return _BAD
        elem = args[0]
        out = [_convert(elem, v, f"{key}.{i}", md, ctx) for i, v in enumerate(value)]
        return _BAD if any(o is _BAD for o in out) else tuple(out)
    if tp is bool:
        if not isinstance(value, bool):
            ctx.err(key, f"expected true | false, got {_show(value)}")
            return _BAD
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (isinstance(value, float) and value.is_integer()):
            ctx.err(key, f"expected an integer, got {_show(value)}" + (f"; allowed: {_range_text(md)}" if _range_text(md) else ""))
            return _BAD
        value = int(value)
        return value if _check_range(value, md, key, ctx) else _BAD
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            ctx.err(key, f"expected a number, got {_show(value)}" + (f"; allowed: {_range_text(md)}" if _range_text(md) else ""))
            return _BAD
        value = float(value)
        if not math.isfinite(value):
            ctx.err(key, f"expected a finite number, got {value!r}")
            return _BAD
        return value if _check_range(value, md, key, ctx) else _BAD
    if tp is str:
        if not isinstance(value, str):
            ctx.err(key, f"expected a string, got {_show(value)}")
            return _BAD
        value = str(value)
        if md.get("choices") and value not in md["choices"]:
            ctx.err(key, f"{value!r} is not allowed; allowed: {_range_text(md)}")
            return _BAD
        if md.get("pattern") and not re.match(md["pattern"], value):
            ctx.err(key, f"{value!r} is not a valid name (letters, digits, _ and -, starting with a letter or _)")
            return _BAD
        return value
    raise TypeError(f"unsupported schema type {tp} at {key}")  # pragma: no cover


def _show(v) -> str:
    s = repr(v)
    return f"{type(v).__name__} {s if len(s) < 60 else s[:57] + '...'}"


def _free_form(value, key: str, ctx: _Ctx):
    if value is None:
        return {}
    if not isinstance(value, dict):
        ctx.err(key, f"expected a mapping of name -> value, got {_show(value)}")
        return _BAD
    out, ok = {}, True
    for k, v in value.items():
        kk = f"{key}.{k}"
        if isinstance(v, _OverrideStr):
            try:
                v = yaml.safe_load(str(v))
            except yaml.YAMLError:
                v = str(v)
        if not isinstance(k, str) or not _IDENT.match(k):
            ctx.err(kk, "names must be identifiers (letters, digits, _)")
            ok = False
        elif isinstance(v, bool) or isinstance(v, str):
            out[k] = v
        elif isinstance(v, (int, float)):
            if not math.isfinite(v):
                ctx.err(kk, f"expected a finite number, got {v!r}")
                ok = False
            else:
                out[k] = v
        elif isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
            out[k] = list(v)
        else:
            ctx.err(kk, f"expected a number, true | false, a string or a non-empty list of finite numbers, got {_show(v)}")
            ok = False
    return out if ok else _BAD


def _build(cls, raw, key: str, ctx: _Ctx):
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        ctx.err(key or "(top level)", f"expected a mapping, got {_show(raw)}")
        return cls()
    fields = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
    for k in raw:
        if k not in fields:
            ctx.err(f"{key}.{k}" if key else str(k), f"unknown key; allowed in {key or 'the top level'}: {', '.join(fields)}")
    hints = _hints(cls)
    kw = {}
    for name, f in fields.items():
        if name not in raw:
            continue
        v = _convert(hints[name], raw[name], f"{key}.{name}" if key else name, f.metadata, ctx)
        if v is not _BAD:
            kw[name] = v
    return cls(**kw)


# ---------------------------------------------------------------------------------------------------- cross checks
def _cross_check(s: Scenario, ctx: _Ctx, base_dir: Path) -> str:
    """Checks between keys. Returns the resolved vehicle file path."""
    from .vehicle import VehicleFileError, resolve_vehicle_path

    X, Y = s.world.field_size_m

    def inside(p, k):
        if not (0.0 <= p[0] <= X and 0.0 <= p[1] <= Y):
            ctx.err(k, f"{list(p)} lies outside the field; allowed: x in [0, {X:g}], y in [0, {Y:g}] (world.field_size_m)")

    # species
    names = [sp.name for sp in s.flowers.species]
    if not names:
        ctx.err("flowers.species", "at least one species is needed")
    for i, n in enumerate(names):
        if names.index(n) != i:
            ctx.err(f"flowers.species.{i}.name", f"duplicate species name {n!r}")
    for i, fl in enumerate(s.flowers.explicit):
        if fl.species is not None and fl.species not in names:
            ctx.err(f"flowers.explicit.{i}.species", f"unknown species {fl.species!r}; allowed: {', '.join(names)}")
        inside(fl.position_m, f"flowers.explicit.{i}.position_m")
    for i, p in enumerate(s.flowers.patches):
        k = f"flowers.patches.{i}"
        for j, n in enumerate(p.species):
            if n not in names:
                ctx.err(f"{k}.species.{j}", f"unknown species {n!r}; allowed: {', '.join(names)}")
        if p.fractions and len(p.fractions) != len(p.species):
            ctx.err(f"{k}.fractions", f"needs one fraction per listed species ({len(p.species)}), got {len(p.fractions)}")
        if p.fractions and sum(p.fractions) <= 0:
            ctx.err(f"{k}.fractions", "must not all be zero")
        if p.shape in ("disc", "rect") and p.count < 1:
            ctx.err(f"{k}.count", f"a {p.shape} patch needs count >= 1")
        if p.shape == "rows" and p.count != 0:
            ctx.err(f"{k}.count", "a rows patch takes its count from n_rows x plants_per_row x flowers_per_plant; leave count at 0")
        if p.height_m[0] > p.height_m[1]:
            ctx.err(f"{k}.height_m", f"expected [min, max] with min <= max, got {list(p.height_m)}")
        if p.species_by_row and not p.species:
            ctx.err(f"{k}.species", "species_by_row needs the list of species, one per row (cycled)")
        inside(p.center_m, f"{k}.center_m")
    n_flowers = len(s.flowers.explicit) + sum(
        p.n_rows * p.plants_per_row * p.flowers_per_plant if p.shape == "rows" else p.count for p in s.flowers.patches)
    if n_flowers > 200000:
        ctx.err("flowers", f"{n_flowers} flowers in total; allowed: at most 200000")
    # hives
    if not s.hives:
        ctx.err("hives", "at least one hive is needed")
    for i, h in enumerate(s.hives):
        inside(h.position_m, f"hives.{i}.position_m")
    # placement
    pl = s.swarm.placement
    n = s.swarm.n_vehicles
    r_col = s.task.collision_radius_m if s.task.collision_radius_m is not None else 0.105
    if pl.mode in ("hive", "grid", "random") and pl.spacing_m < 2 * r_col:
        ctx.err("swarm.placement.spacing_m", f"{pl.spacing_m:g} m would start vehicles in collision; allowed: >= 2 x collision radius = {2 * r_col:g} m")
    if pl.mode == "explicit" and len(pl.positions_m) != n:
        ctx.err("swarm.placement.positions_m", f"explicit placement needs one position per vehicle ({n}), got {len(pl.positions_m)}")
    if pl.mode != "explicit" and pl.positions_m:
        ctx.err("swarm.placement.positions_m", f"only used with mode: explicit (mode is {pl.mode!r})")
    if pl.mode == "hive" and s.hives:
        cap = sum(len(hex_spots(h.radius_m, pl.spacing_m)) for h in s.hives)
        if cap < n:
            ctx.err("swarm.placement", f"the hive pads hold only {cap} vehicles at spacing_m = {pl.spacing_m:g} m; "
                                       f"allowed: n_vehicles <= {cap} (enlarge hives.*.radius_m or add hives)")
    # control
    c = s.control
    if c.policy not in ("baseline", "hover", "none") and not _POLICY_REF.match(c.policy):
        ctx.err("control.policy", f"{c.policy!r}; allowed: baseline, hover, none, or a reference 'package.module:callable'")
    if c.allocator.resume_case_c >= c.allocator.return_case_c:
        ctx.err("control.allocator.resume_case_c", f"must be below return_case_c ({c.allocator.return_case_c:g} °C)")
    # environment
    zlo, zhi = s.env.waypoint_z_m
    if zlo >= zhi:
        ctx.err("env.waypoint_z_m", f"expected [min, max] with min < max, got {list(s.env.waypoint_z_m)}")
    # time
    sim = s.simulation
    if s.dt > 2.0e-3 or s.dt < 1.0e-5:
        ctx.err("simulation.substeps", f"gives dt = {s.dt:.3g} s; allowed: dt in [1e-05, 0.002] s")
    if s.output.recording_rate_hz > sim.control_rate_hz:
        ctx.err("output.recording_rate_hz", f"{s.output.recording_rate_hz:g} Hz; allowed: <= simulation.control_rate_hz ({sim.control_rate_hz:g} Hz)")
    if sim.duration_s > 0 and sim.duration_s < s.control_dt:
        ctx.err("simulation.duration_s", f"{sim.duration_s:g} s is shorter than one control period ({s.control_dt:.4g} s)")
    # vehicle file: paths relative to the scenario file first
    vpath = ""
    cand = Path(s.swarm.vehicle)
    if not cand.is_absolute() and (base_dir / cand).is_file():
        cand = base_dir / cand
    try:
        vpath = str(resolve_vehicle_path(cand if cand.is_file() else s.swarm.vehicle).resolve())
    except VehicleFileError as e:
        ctx.err("swarm.vehicle", str(e))
    return vpath


def hex_spots(radius_m: float, spacing_m: float) -> np.ndarray:
    """Start spots on a pad: a hexagonal lattice of the given spacing within the radius, (K, 2) offsets
    [m], nearest the centre first."""
    k = int(math.ceil(radius_m / spacing_m)) + 1
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    x = spacing_m * (i + 0.5 * j)
    y = spacing_m * (math.sqrt(3) / 2) * j
    pts = np.stack([x.ravel(), y.ravel()], 1)
    d = np.hypot(pts[:, 0], pts[:, 1])
    keep = d <= radius_m + 1e-9
    pts, d = pts[keep], d[keep]
    order = np.lexsort((np.arctan2(pts[:, 1], pts[:, 0]), np.round(d, 9)))
    return pts[order]


# ---------------------------------------------------------------------------------------------------- loading
def shipped_scenarios() -> list[str]:
    names = set()
    for d in (PACKAGE_SCENARIOS, REPO_SCENARIOS):
        if d.is_dir():
            names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


def resolve_scenario_path(path_or_name: str | Path) -> Path:
    """A path to an existing file, or a shipped name (`pollination` -> scenarios/pollination.yaml,
    looked up in the installed package first, then in the source tree)."""
    p = Path(path_or_name)
    if p.is_file():
        return p
    stem = p.name[:-5] if p.name.endswith(".yaml") else p.name
    if p.parent == Path(".") or str(p.parent) == "scenarios":
        for d in (PACKAGE_SCENARIOS, REPO_SCENARIOS):
            c = d / f"{stem}.yaml"
            if c.is_file():
                return c
    raise ScenarioError(str(path_or_name), [("", f"scenario file not found; give a path to a YAML file or one of "
                                                 f"the shipped scenarios: {', '.join(shipped_scenarios()) or '(none found)'}")])


def _apply_overrides(raw: dict, overrides: dict[str, Any], ctx: _Ctx) -> None:
    for k0, v in overrides.items():
        k = OVERRIDE_ALIASES.get(k0, k0)
        parts = str(k).split(".")
        if not k or any(not p for p in parts):
            ctx.err(f"override {k0}", "expected a dotted key path such as simulation.seed")
            continue
        node = raw
        ok = True
        for i, part in enumerate(parts[:-1]):
            where = ".".join(parts[: i + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    ctx.err(where, f"override {k0}: list index {part!r} out of range (the list has {len(node)} items)")
                    ok = False
                    break
                node = node[int(part)]
            elif isinstance(node, dict):
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
            else:
                ctx.err(where, f"override {k0}: {where} is not a mapping")
                ok = False
                break
        if not ok:
            continue
        last = parts[-1]
        val = _OverrideStr(v) if isinstance(v, str) else copy.deepcopy(v)
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                ctx.err(k, f"override {k0}: list index {last!r} out of range (the list has {len(node)} items)")
                continue
            node[int(last)] = val
        elif isinstance(node, dict):
            node[last] = val
        else:
            ctx.err(k, f"override {k0}: parent is not a mapping")


def load_scenario(path_or_name: str | Path = DEFAULT_SCENARIO, overrides: dict[str, Any] | None = None) -> Scenario:
    """Reads, overrides and validates a scenario; raises ScenarioError listing every problem."""
    path = resolve_scenario_path(path_or_name)
    try:
        text = path.read_text()
    except OSError as e:
        raise ScenarioError(str(path), [("", f"cannot read: {e}")]) from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ScenarioError(str(path), [("", f"not valid YAML: {e}")]) from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(str(path), [("", f"expected a mapping of sections at the top level, got {_show(raw)}")])
    return scenario_from_dict(raw, overrides, source_path=str(path), source_text=text, default_name=path.stem)


def scenario_from_dict(raw: dict, overrides: dict[str, Any] | None = None, source_path: str = "<dict>",
                       source_text: str = "", default_name: str = "scenario") -> Scenario:
    """Validates a scenario given as a mapping (e.g. `Scenario.to_dict()` or an embedded recording)."""
    ctx = _Ctx()
    raw = copy.deepcopy(raw)
    if overrides:
        if not isinstance(overrides, dict):
            raise ScenarioError(source_path, [("", f"overrides must be a mapping of dotted key -> value, got {_show(overrides)}")])
        _apply_overrides(raw, overrides, ctx)  # path errors are collected with the validation errors
    raw.setdefault("name", default_name)
    scn = _build(Scenario, raw, "", ctx)
    if ctx.errors:
        raise ScenarioError(source_path, ctx.errors)
    base = Path(source_path).resolve().parent if source_path not in ("", "<dict>") else Path.cwd()
    vpath = _cross_check(scn, ctx, base)
    if ctx.errors:
        raise ScenarioError(source_path, ctx.errors)
    return dataclasses.replace(scn, source_path=source_path, source_text=source_text or yaml.safe_dump(raw, sort_keys=False),
                               vehicle_path=vpath)


# ---------------------------------------------------------------------------------------------------- docs
def schema_rows(cls=Scenario, prefix: str = "") -> list[tuple[str, str, str, str, str, str]]:
    """(key, type, unit, default, allowed, description) for every key, depth first (docs/scenarios.md)."""
    rows = []
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        if f.metadata.get("internal"):
            continue
        key = f"{prefix}{f.name}"
        tp = hints[f.name]
        md = f.metadata
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        default = f.default if f.default is not dataclasses.MISSING else (f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        if dataclasses.is_dataclass(tp):
            rows.append((key, "mapping", "", "", "", md.get("doc", "")))
            rows += schema_rows(tp, key + ".")
            continue
        if origin is tuple and args and dataclasses.is_dataclass(args[0]):
            n = len(default) if default else 0
            rows.append((key, f"list of mappings", "", f"{n} item(s)" if n else "[]", "", md.get("doc", "")))
            rows += schema_rows(args[0], key + "[].")
            continue
        dflt = yaml.safe_dump(_to_plain(default), default_flow_style=True).strip().removesuffix("...").strip()
        rows.append((key, _type_name(tp), md.get("unit", "-"), dflt, _range_text(md), md.get("doc", "")))
    return rows


def schema_markdown() -> str:
    out = ["| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
    esc = lambda x: str(x).replace("|", "\\|")  # noqa: E731
    for k, t, u, d, a, doc in schema_rows():
        dd = f"`{esc(d)}`" if d else ""
        out.append(f"| `{k}` | {esc(t)} | {esc(u)} | {dd} | {esc(a)} | {esc(doc)} |")
    return "\n".join(out)


if __name__ == "__main__":  # python -m fwmav_swarm.scenario  -> the key table of docs/scenarios.md
    print(schema_markdown())
