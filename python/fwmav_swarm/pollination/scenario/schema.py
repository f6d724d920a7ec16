"""The scenario schema: typed, frozen dataclasses, one per section of a scenario file.

Every field is declared with `_f(default, unit, doc, lo, hi, ...)`; the validator (validator.py) checks a
file against these declarations and docs/scenarios.md is generated from them (docs.py).
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any

import yaml

from ...vehicle import DEFAULT_VEHICLE

class ScenarioError(ValueError):
    """A scenario file (or override) is missing, malformed, or holds a disallowed value.

    `file`: the scenario file; `errors`: list of (dotted key path, message)."""

    def __init__(self, file: str, errors: list[tuple[str, str]]):
        self.file = str(file)
        self.errors = list(errors)
        lines = [f"{self.file}: {k}: {m}" if k else f"{self.file}: {m}" for k, m in self.errors]
        super().__init__("\n".join(lines) if len(lines) != 1 else lines[0])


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
IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
POLICY_REF = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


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
    vehicle: str = _f(DEFAULT_VEHICLE, "-", "vehicle parameter file: a shipped name (fwmav-swarm vehicle) or a path (relative to the scenario file)")
    heatsink: bool = _f(False, "-", "fit a heatsink on each motor (sec. 3.6.5: doubles the case heat capacity; 0.97 g each, 1.94 g on the body)")
    variation: Variation = _f(factory=Variation, doc="vehicle-to-vehicle variation")
    placement: Placement = _f(factory=Placement, doc="initial placement")


# ---- control
@dataclass(frozen=True)
class Allocator:
    return_case_c: float = _f(65.0, "°C", "baseline policy: fly back to land (on the hive, or in the field with cool_in_field) before the hotter motor case reaches this (the case extrapolated at its sensed heating rate over the flight to the landing spot)", 30.0, 120.0)
    resume_case_c: float = _f(40.0, "°C", "baseline policy: take off again once both cases have cooled to this", 20.0, 120.0)
    cruise_height_m: float | None = _f(None, "m", "transit height; null = highest flower + task.hover_height_m + 0.3 m", 0.1, 50.0)
    cruise_speed_mps: float = _f(0.4, "m/s", "transit speed of the waypoint set point", 0.01, 3.0)
    cool_in_field: bool = _f(False, "-", "baseline policy: land to cool on the ground beside the flowers (clear of them and of the other vehicles) and fly on from there, instead of flying back to the hive; with nothing to do it lands where it is and waits")


@dataclass(frozen=True)
class Control:
    policy: str = _f("baseline", "-", "baseline (thermal-aware allocator), hover (take off and hold above the start spot at allocator.cruise_height_m), none (motors off), or 'module:callable' (a policy reference)")
    action_mode: str = _f("waypoint", "-", "environment actions: waypoint (target position for the PID stack), velocity (set-point velocity for the PID stack), wrench (F_z, tau_x, tau_y), drive (V_pp, V_b per wing)", choices=("waypoint", "velocity", "wrench", "drive"))
    pid: FreeForm = _f(factory=dict, doc="PID gains overriding the controller's defaults (names and SI units of fwmav_swarm.control.Gains); empty = defaults")
    sensing: FreeForm = _f(factory=dict, doc="sensing parameters overriding the defaults by name: mocap_<field of fwmav_swarm.control.sensing.MocapConfig>, imu_<field of ImuConfig> (SI); empty = defaults")
    allocator: Allocator = _f(factory=Allocator, doc="baseline policy parameters")


# ---- simulation
@dataclass(frozen=True)
class Simulation:
    dt_s: float = _f(3.0e-4, "s", "largest engine substep: a control period is substeps = ceil(1 / (control_rate_hz dt_s)) substeps of dt = 1 / (control_rate_hz substeps) <= dt_s, so that it is whole substeps (ignored when substeps is set)", 1.0e-5, 2.0e-3)
    substeps: int | None = _f(None, "-", "substeps per control period; null = ceil(1 / (control_rate_hz dt_s)); dt = 1 / (control_rate_hz substeps) either way", 1, 100000)
    control_rate_hz: float = _f(23.0, "Hz", "control updates per second (default one per 23 Hz wing beat, sec. 6.3)", 1.0, 1000.0)
    duration_s: float = _f(300.0, "s", "simulated time (the run may end earlier: task.end_when_done)", 0.0, 1.0e6, lo_open=True)
    seed: int = _f(0, "-", "master seed: flower field, placement, wind, sensor noise, variation (unless swarm.variation.seed)", 0, 2**32 - 1)
    threads: int = _f(0, "-", "engine threads (0 = all cores)", 0, 1024)
    checkpoint_s: float = _f(30.0, "s", "simulated time between two checkpoints of `run` (rounded to whole control periods, at least one): the state and the recording so far are saved in the output directory, so `run --resume DIR` continues from there and a hard kill loses at most this much", 0.0, 1.0e6, lo_open=True)
    fidelity: str = _f("full", "-", "full: the engine (wings, motors, flexures every substep); averaged: body, motor currents and thermal nodes per control period from each vehicle's calibrated stroke-averaged wrench map and the full model's measured damping (fwmav_swarm.averaged, docs/model.md)", choices=("full", "averaged"))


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
    approach: float = _f(0.0, "reward / m", "shaping for training: per metre the vehicle came closer in the step to the visit point of its nearest useful flower (one where a visit now would deliver or pick up pollen; TaskModel.useful_flowers), judged with the flowers useful at the step's start; 0 = off", -1e6, 1e6)
    approach_land_above_c: float | None = _f(None, "°C", "shaping for training, with approach: while the hotter case of a vehicle is at or above this temperature (judged at the step's end), its approach term rewards height lost towards the ground (per metre, down to its resting height) instead of progress towards a flower, so that a hot vehicle is taught to land and cool; null = off", 30.0, 200.0)
    approach_rest_above_c: float | None = _f(None, "°C", "shaping for training, with approach: a vehicle that starts the step resting (on the ground or a hive) with its hotter case at or above this temperature gets no approach term, so that taking off before it has cooled earns nothing; null = off", 30.0, 200.0)
    hover: float = _f(0.0, "reward / s", "shaping for training: per second while the vehicle is in the game, times max(0, 1 - d / task.hover_point_radius_m), d = its distance to the hover point task.hover_point_height_m above the centre of its nearest hive (1 at the point, 0 from task.hover_point_radius_m away); 0 = off", -1e6, 1e6)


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
    geofence_height_m: float | None = _f(None, "m", "training geofence: a live vehicle whose CoM rises above this height ends as crashed (status crashed, task.reward.crash), so that flying away is no escape from a crash; null = no ceiling", 0.01, 1000.0)
    geofence_radius_m: float | None = _f(None, "m", "training geofence: a live vehicle whose CoM is farther than this horizontally from the centre of every hive ends as crashed (status crashed, task.reward.crash); null = no limit", 0.01, 1.0e6)
    hover_point_height_m: float = _f(0.75, "m", "task.reward.hover: height of the hover point above the ground (over the nearest hive's centre)", 0.0, 100.0)
    hover_point_radius_m: float = _f(0.75, "m", "task.reward.hover: distance from the hover point at which the hover term falls to 0", 0.01, 100.0)
    landed_speed_mps: float = _f(0.05, "m/s", "a vehicle on a hive pad below this speed (or with the engine's landed event) is landed", 0.0, 5.0)
    end_when_done: bool = _f(False, "-", "`run` ends once every flower is pollinated (summary.json end_reason: all_flowers_pollinated); it always ends when no vehicle is left")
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
    flower_order: str = _f("nearest", "-", "observations: which K flowers fill the flower rows: nearest = the K nearest; useful = the nearest flowers where a visit would deliver or pick up pollen (the row's useful flag) first, then the nearest others", choices=("nearest", "useful"))
    k_vehicles: int = _f(3, "-", "observations: the K nearest other live vehicles (relative sensed position and velocity); zero-padded with present = 0", 0, 256)
    max_cycles: int | None = _f(None, "-", "environment steps (control periods) before truncation; null = simulation.duration_s / control period", 1, 10**9)
    waypoint_z_m: tuple[float, float] = _f((0.0, 2.0), "m", "waypoint mode: action z in [-1, 1] maps linearly onto this height range (x, y onto the field); a target below the touchdown height (resting CoM height + 0.02 m = 0.17 m for the thesis vehicle) lands the vehicle", 0.0, 100.0)
    waypoint_speed_mps: float = _f(0.5, "m/s", "waypoint mode: the PID set point moves towards the target at most this fast", 0.01, 5.0)
    velocity_max_mps: float = _f(0.5, "m/s", "velocity mode: the set point moves at (a_x, a_y, a_z) x this; it stays inside the field and env.waypoint_z_m", 0.01, 5.0)
    wrench_fz_fraction: float = _f(0.5, "-", "wrench mode: F_z = weight x (1 + a_0 x this)", 0.0, 2.0)
    wrench_torque_nm: float = _f(4.0e-4, "N m", "wrench mode: tau_x, tau_y = a_1, a_2 x this", 0.0, 1.0e-2, lo_open=True)
    drive_vpp_span_v: float = _f(1.0, "V", "drive mode: V_pp per wing = the vehicle's calibrated trim + a x this (clipped to [0, 10] V)", 0.0, 10.0, lo_open=True)
    drive_vb_span_v: float = _f(0.3, "V", "drive mode: V_b per wing = 2.5 V + a x this", 0.0, 2.5, lo_open=True)
    thermal_guard_c: float | None = _f(None, "°C", "waypoint and velocity modes: a scripted thermal guard under the policy, as a motor driver's thermal cut-out: an airborne vehicle whose sensed hotter case is at or above this is landed where it is (its action replaced by straight down), and a landed one cannot take off until both sensed cases are below env.thermal_resume_c; null = off (the policy alone decides)", 30.0, 200.0)
    thermal_resume_c: float = _f(40.0, "°C", "with env.thermal_guard_c: a vehicle landed (or resting) with a sensed case at or above this stays down", 20.0, 200.0)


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
        if s.substeps is not None:
            return int(s.substeps)
        # the fewest whole substeps per control period that are no longer than dt_s (1e-9: a dt_s that
        # divides the period exactly is not rounded up by floating point)
        return max(1, int(math.ceil(1.0 / (s.control_rate_hz * s.dt_s) - 1e-9)))

    @property
    def dt(self) -> float:
        """Engine substep [s]: one control period (1 / control_rate_hz) in exactly `substeps` substeps."""
        return 1.0 / (self.simulation.control_rate_hz * self.substeps)

    @property
    def control_dt(self) -> float:
        """Control period actually used [s] = substeps x dt."""
        return self.substeps * self.dt

    @property
    def n_control_steps(self) -> int:
        return int(round(self.simulation.duration_s / self.control_dt))

    @property
    def checkpoint_every(self) -> int:
        """Control periods between two checkpoints (simulation.checkpoint_s, at least one)."""
        return max(1, int(round(self.simulation.checkpoint_s / self.control_dt)))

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

    def with_fixed_vehicles(self) -> "Scenario":
        """This scenario with its vehicles' variation seed written out (when it follows
        simulation.seed), so that changing simulation.seed afterwards re-seeds flowers, placement,
        wind and noise but keeps the vehicles, and with them their calibration (the envs' episodes)."""
        v = self.swarm.variation
        if not v.enabled or v.seed is not None:
            return self
        return dataclasses.replace(self, swarm=dataclasses.replace(
            self.swarm, variation=dataclasses.replace(v, seed=int(self.simulation.seed))))

    @property
    def crash_speed_mps(self) -> float | None:
        """The impact speed that counts as a crash [m/s] set by the scenario (`task.impact_speed_mps`,
        else `world.ground.crash_speed_mps`), or None: the vehicle file's `ground.crash_speed` holds."""
        if self.task.impact_speed_mps is not None:
            return self.task.impact_speed_mps
        return self.world.ground.crash_speed_mps

    def to_dict(self) -> dict:
        """The complete scenario with every default filled in (plain YAML types; loads back identically)."""
        return to_plain(self)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def load_vehicle(self):
        """The vehicle of this scenario with the world's air, ambient temperature and ground and the
        heatsink choice applied."""
        from ...vehicle import Vehicle
        v = Vehicle.load(self.vehicle_path or self.swarm.vehicle).copy()
        v.p["environment"]["air_density"] = self.world.air_density_kg_m3
        v.p["environment"]["ambient_temperature"] = self.world.ambient_temperature_c
        v.p["thermal"]["heatsink"] = bool(self.swarm.heatsink)
        crash = self.crash_speed_mps
        if crash is not None:  # the engine's `crashed` event then uses the task's impact speed
            v.p["ground"]["crash_speed"] = crash
        if self.world.ground.friction is not None:
            v.p["ground"]["friction"] = self.world.ground.friction
        v.validate()
        return v


def to_plain(obj):
    if dataclasses.is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.metadata.get("internal")}
    if isinstance(obj, tuple):
        return [to_plain(x) for x in obj]
    if isinstance(obj, dict):
        return {k: to_plain(v) for k, v in obj.items()}
    return obj


