"""Loading a scenario: find the file (a path or a shipped name), apply `--set` overrides, validate,
cross-check keys against each other, resolve the vehicle file; and the controllers' part of the
configuration (`controller_config`)."""
from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ...files import read_yaml
from .schema import POLICY_REF, Scenario, ScenarioError
from .validator import Ctx, OverrideStr, build, show

PACKAGE_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"          # installed by CMake (pip install .)
REPO_SCENARIOS = Path(__file__).resolve().parents[4] / "scenarios"         # source tree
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



def controller_config(scn: Scenario):
    """(Gains, MocapConfig, ImuConfig) of fwmav_swarm.control.pid / fwmav_swarm.control.sensing with the scenario's
    `control.pid` and `control.sensing` applied by name: `control.pid.<field of Gains>`,
    `control.sensing.mocap_<field of MocapConfig>`, `control.sensing.imu_<field of ImuConfig>`.
    Unknown names raise ScenarioError listing the allowed ones (imported lazily: the controllers
    are a separate module)."""
    from ...control.pid import Gains
    from ...control.sensing import ImuConfig, MocapConfig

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
                                                   "fwmav_swarm.control.sensing.MocapConfig / ImuConfig)"))
    if errors:
        raise ScenarioError(scn.source_path, errors)
    return gains, mocap, imu


def _cross_check(s: Scenario, ctx: Ctx, base_dir: Path) -> str:
    """Checks between keys. Returns the resolved vehicle file path."""
    from ...vehicle import VehicleFileError, resolve_vehicle_path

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
    if c.policy not in ("baseline", "hover", "none") and not POLICY_REF.match(c.policy):
        ctx.err("control.policy", f"{c.policy!r}; allowed: baseline, hover, none, or a reference 'package.module:callable'")
    if c.allocator.resume_case_c >= c.allocator.return_case_c:
        ctx.err("control.allocator.resume_case_c", f"must be below return_case_c ({c.allocator.return_case_c:g} °C)")
    # environment
    zlo, zhi = s.env.waypoint_z_m
    if zlo >= zhi:
        ctx.err("env.waypoint_z_m", f"expected [min, max] with min < max, got {list(s.env.waypoint_z_m)}")
    if s.env.thermal_guard_c is not None and s.env.thermal_resume_c >= s.env.thermal_guard_c:
        ctx.err("env.thermal_resume_c", f"must be below env.thermal_guard_c ({s.env.thermal_guard_c:g} °C)")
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


def _apply_overrides(raw: dict, overrides: dict[str, Any], ctx: Ctx) -> None:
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
        val = OverrideStr(v) if isinstance(v, str) else copy.deepcopy(v)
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
    text, raw = read_yaml(path, lambda m: ScenarioError(str(path), [("", m)]))
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(str(path), [("", f"expected a mapping of sections at the top level, got {show(raw)}")])
    return scenario_from_dict(raw, overrides, source_path=str(path), source_text=text, default_name=path.stem)


def scenario_from_dict(raw: dict, overrides: dict[str, Any] | None = None, source_path: str = "<dict>",
                       source_text: str = "", default_name: str = "scenario") -> Scenario:
    """Validates a scenario given as a mapping (e.g. `Scenario.to_dict()` or an embedded recording)."""
    ctx = Ctx()
    raw = copy.deepcopy(raw)
    if overrides:
        if not isinstance(overrides, dict):
            raise ScenarioError(source_path, [("", f"overrides must be a mapping of dotted key -> value, got {show(overrides)}")])
        _apply_overrides(raw, overrides, ctx)  # path errors are collected with the validation errors
    raw.setdefault("name", default_name)
    scn = build(Scenario, raw, "", ctx)
    if ctx.errors:
        raise ScenarioError(source_path, ctx.errors)
    base = Path(source_path).resolve().parent if source_path not in ("", "<dict>") else Path.cwd()
    vpath = _cross_check(scn, ctx, base)
    if ctx.errors:
        raise ScenarioError(source_path, ctx.errors)
    return dataclasses.replace(scn, source_path=source_path, source_text=source_text or yaml.safe_dump(raw, sort_keys=False),
                               vehicle_path=vpath)


