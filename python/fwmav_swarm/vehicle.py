"""Vehicle parameter files: loading, validation, unit conversion and derived geometry.

A vehicle file is YAML with sections of `{value, unit, source}` entries (see
`data/vehicles/thesis_3g2.yaml`, the default). A file may start from another with
`base: NAME_OR_PATH` and override only some entries. Everything is converted to SI on load.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.special import beta as beta_fn, betainc, roots_jacobi

from . import effects as fx
from .files import read_yaml
from .units import to_si

DATA_DIR = Path(__file__).resolve().parent / "data" / "vehicles"
BENCH_VEHICLE = "thesis_3g2"  # the thesis's Table 6.1 vehicle as modelled: the complete file (every key), which a
#                               file without `base:` extends, and the vehicle of the bench and model checks
DEFAULT_VEHICLE = "thesis_3g2_flight"  # the vehicle that flew: the bench vehicle with what `diagnose thesis` named


class VehicleFileError(ValueError):
    """A vehicle file is missing, malformed, or holds a value of the wrong form."""


def vehicle_hash(vehicle) -> str:
    """A short hash of a vehicle's parameters (the key of per-process calibration and model caches)."""
    import hashlib
    import json
    return hashlib.sha1(json.dumps(vehicle.p, sort_keys=True, default=str).encode()).hexdigest()[:16]


def resolve_vehicle_path(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    cand = DATA_DIR / f"{name_or_path}.yaml"
    if cand.exists():
        return cand
    shipped = sorted(x.stem for x in DATA_DIR.glob("*.yaml"))
    raise VehicleFileError(f"vehicle file {str(name_or_path)!r} not found; give a path to a YAML file "
                           f"or one of the shipped vehicles: {', '.join(shipped)}")


def _read_yaml(path: Path) -> dict:
    _, data = read_yaml(path, lambda m: VehicleFileError(f"{path}: {m}"))
    if not isinstance(data, dict):
        raise VehicleFileError(f"{path}: expected a mapping of sections at the top level")
    return data


def _merge(base: dict, over: dict, path: Path) -> dict:
    out = copy.deepcopy(base)
    for sec, entries in over.items():
        if sec in ("name", "description", "base"):
            out[sec] = entries
            continue
        if sec == "effects":
            out.setdefault("effects", {})
            if entries is None:
                continue
            if not isinstance(entries, dict):
                raise VehicleFileError(f"{path}: 'effects' must be a mapping of effect name -> {{on, params}}")
            for k, v in entries.items():
                out["effects"][k] = v
            continue
        if sec not in base:
            raise VehicleFileError(f"{path}: unknown section {sec!r}; allowed: "
                                   f"{', '.join(k for k in base if k not in ('name', 'description'))}")
        if not isinstance(entries, dict):
            raise VehicleFileError(f"{path}: section {sec!r} must be a mapping of parameters")
        for k, v in entries.items():
            if k not in base[sec]:
                raise VehicleFileError(f"{path}: unknown parameter {sec}.{k}; allowed in {sec}: {', '.join(base[sec])}")
            out[sec][k] = v
    return out


def load_raw(path: Path, depth: int = 0) -> dict:
    """The entries ({value, unit, source} per key, as written) of a vehicle file merged over its bases."""
    if depth > 5:
        raise VehicleFileError(f"{path}: 'base' chain too deep (cycle?)")
    data = _read_yaml(path)
    base_name = data.get("base")
    if base_name is None:
        if path.resolve() != resolve_vehicle_path(BENCH_VEHICLE).resolve():
            base = load_raw(resolve_vehicle_path(BENCH_VEHICLE), depth + 1)
            return _merge(base, data, path)
        return data
    base = load_raw(resolve_vehicle_path(base_name), depth + 1)
    return _merge(base, data, path)


@dataclass
class Vehicle:
    """A vehicle with all parameters in SI (temperatures in °C).

    `p[section][key]` holds the converted values; `sources[section][key]` where each came from.
    """

    name: str
    description: str
    p: dict[str, dict[str, Any]]
    sources: dict[str, dict[str, str]]
    effects: dict[str, dict[str, Any]] = field(default_factory=dict)  # name -> {"on": bool, "params": [..]}

    path: str = ""

    # ---------------------------------------------------------------- loading
    @classmethod
    def load(cls, name_or_path: str | Path = DEFAULT_VEHICLE) -> "Vehicle":
        path = resolve_vehicle_path(name_or_path)
        raw = load_raw(path)
        p: dict[str, dict[str, Any]] = {}
        src: dict[str, dict[str, str]] = {}
        for sec, entries in raw.items():
            if sec in ("name", "description", "base", "effects"):
                continue
            p[sec], src[sec] = {}, {}
            for k, e in entries.items():
                where = f"{path}: {sec}.{k}"
                if not isinstance(e, dict) or "value" not in e or "unit" not in e:
                    raise VehicleFileError(f"{where}: expected {{value: ..., unit: ..., source: ...}}, got {e!r}")
                v = e["value"]
                if isinstance(v, bool):
                    p[sec][k] = v
                elif isinstance(v, (int, float)) or (isinstance(v, list) and all(isinstance(x, (int, float)) for x in v)):
                    conv = to_si(v, e["unit"], where)
                    vals = conv if isinstance(conv, list) else [conv]
                    if not all(math.isfinite(x) for x in vals):
                        raise VehicleFileError(f"{where}: value must be finite, got {v!r}")
                    p[sec][k] = conv
                else:
                    raise VehicleFileError(f"{where}: value must be a number, a list of numbers or a boolean, got {v!r}")
                src[sec][k] = str(e.get("source", ""))
        v = cls(name=str(raw.get("name", path.stem)), description=str(raw.get("description", "")),
                p=p, sources=src, path=str(path))
        v.effects = {}
        for name, spec in (raw.get("effects") or {}).items():
            v.set_effect_from_file(name, spec, path)
        v.validate()
        return v

    def set_effect_from_file(self, name: str, spec: Any, path: Path | str) -> None:
        try:
            eff = fx.get(name)
        except ValueError as e:
            raise VehicleFileError(f"{path}: effects.{name}: {e}") from None
        if not isinstance(spec, dict) or not isinstance(spec.get("enabled"), bool) or set(spec) - {"enabled", "params"}:
            raise VehicleFileError(f"{path}: effects.{name}: expected {{enabled: true|false, params: [..]}}, got {spec!r}")
        params = spec.get("params", [q.typical for q in eff.params])
        if not isinstance(params, list) or len(params) != len(eff.params):
            raise VehicleFileError(f"{path}: effects.{name}.params: expected a list of {len(eff.params)} numbers "
                                   f"({', '.join(q.name + ' [' + q.unit + ']' for q in eff.params)})")
        try:
            self.set_effect(name, spec["enabled"], params)
        except ValueError as e:
            raise VehicleFileError(f"{path}: effects.{name}: {e}") from None

    def set_effect(self, name: str, on: bool, params: list[float] | None = None) -> None:
        eff = fx.get(name)
        vals = [q.typical for q in eff.params] if params is None else [float(x) for x in params]
        for q, x in zip(eff.params, vals):
            lo, hi = q.range
            if not (lo <= x <= hi):
                raise ValueError(f"effect {name}: parameter {q.name} = {x} {q.unit} outside its range [{lo}, {hi}]")
        self.effects[name] = {"on": bool(on), "params": vals}

    def effect_on(self, name: str) -> bool:
        return bool(self.effects.get(name, {}).get("on", False))

    def copy(self) -> "Vehicle":
        return copy.deepcopy(self)

    def validate(self) -> None:
        pos = [("body", "total_mass"), ("wing", "length"), ("wing", "mean_chord"), ("wing", "plate_mass"),
               ("actuator", "gear_ratio"), ("actuator", "winding_resistance"), ("actuator", "motor_constant"),
               ("actuator", "spring_stiffness"), ("actuator", "supply_voltage"), ("thermal", "C1"),
               ("thermal", "C23"), ("thermal", "R4"), ("flexure", "stiffness"), ("environment", "air_density")]
        for sec, k in pos:
            if not self.p[sec][k] > 0:
                raise VehicleFileError(f"{self.path}: {sec}.{k} must be positive, got {self.p[sec][k]}")
        if not 0.5 < self.p["wing"]["r2_hat"] < 0.7:
            raise VehicleFileError(f"{self.path}: wing.r2_hat must lie in (0.5, 0.7) for a valid beta planform")
        n = self.p["wing"]["n_strips"]
        if n != int(n) or not 1 <= n <= 32:
            raise VehicleFileError(f"{self.path}: wing.n_strips must be an integer in [1, 32], got {n}")
        if not 0 < self.p["actuator"]["gear_efficiency"] <= 1:
            raise VehicleFileError(f"{self.path}: actuator.gear_efficiency must be in (0, 1]")
        if len(self.p["body"]["inertia_diag"]) != 3:
            raise VehicleFileError(f"{self.path}: body.inertia_diag must be a list of 3 numbers")
        for sec, k in [("wing", "pitch_axis_fraction"), ("wing", "cop_fraction")]:
            if not 0 <= self.p[sec][k] <= 1:
                raise VehicleFileError(f"{self.path}: {sec}.{k} must be in [0, 1]")
        if self.moving_wing_mass() * 2 + self.damper_mass() >= self.p["body"]["total_mass"]:
            raise VehicleFileError(f"{self.path}: wings and dampers weigh more than body.total_mass")
        self._validate_payload()

    PAYLOAD_KEYS = ("marker_count", "marker_mass_each", "marker_radius", "marker_height", "tether_attached",
                    "tether_mass", "tether_height", "extra_mass", "extra_height")

    def _validate_payload(self) -> None:
        pl = self.p.get("payload")
        if pl is None:
            raise VehicleFileError(f"{self.path}: section 'payload' missing (keys: {', '.join(self.PAYLOAD_KEYS)})")
        for k in self.PAYLOAD_KEYS:
            if k not in pl:
                raise VehicleFileError(f"{self.path}: payload.{k} missing (keys: {', '.join(self.PAYLOAD_KEYS)})")
        n = pl["marker_count"]
        if isinstance(n, bool) or not isinstance(n, (int, float)) or n != int(n) or not 0 <= n <= 50:
            raise VehicleFileError(f"{self.path}: payload.marker_count: expected an integer in [0, 50], got {n!r}")
        if not isinstance(pl["tether_attached"], bool):
            raise VehicleFileError(f"{self.path}: payload.tether_attached: expected true or false, got "
                                   f"{pl['tether_attached']!r}")
        for k in ("marker_mass_each", "tether_mass", "extra_mass", "marker_radius"):
            x = pl[k]
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not x >= 0:
                raise VehicleFileError(f"{self.path}: payload.{k}: expected a number >= 0, got {x!r}")
        for k in ("marker_height", "tether_height", "extra_height"):
            x = pl[k]
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not abs(x) <= 0.5:
                raise VehicleFileError(f"{self.path}: payload.{k}: expected a height within +-500 mm of the CoM, "
                                       f"got {x!r} m")
        th, b = self.p["thermal"], self.p["body"]
        if not isinstance(th.get("heatsink"), bool):
            raise VehicleFileError(f"{self.path}: thermal.heatsink: expected true or false, got {th.get('heatsink')!r}")
        for sec, k, ok, form in (("thermal", "heatsink_mass_each", lambda x: x >= 0, "a mass >= 0 (g)"),
                                 ("body", "motor_height", lambda x: abs(x) <= 0.5, "a height within +-500 mm of the CoM")):
            if k not in self.p[sec]:
                raise VehicleFileError(f"{self.path}: {sec}.{k} missing (expected {form})")
            x = self.p[sec][k]
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not ok(x):
                raise VehicleFileError(f"{self.path}: {sec}.{k}: expected {form}, got {x!r}")
        if self.payload_mass() > 5 * self.p["body"]["total_mass"]:
            raise VehicleFileError(f"{self.path}: payload weighs {1e3 * self.payload_mass():.3g} g, more than 5x "
                                   f"body.total_mass: not a flyable vehicle")

    # ---------------------------------------------------------------- derived quantities
    def moving_wing_mass(self) -> float:
        return self.p["wing"]["plate_mass"] + self.p["wing"]["spar_mass"]

    def damper_mass(self) -> float:
        return 2 * self.p["dampers"]["mass_each"]

    def flight_mass(self) -> float:
        """Mass that flies [kg]: total mass, less the dampers when they are disabled, plus the payload
        (with the heatsinks when fitted, see payload_parts)."""
        m = self.p["body"]["total_mass"]
        m = m if self.p["dampers"]["enabled"] else m - self.damper_mass()
        return m + self.payload_mass()

    def payload_mass(self) -> float:
        """Markers, tether (if attached) and extra mass of the `payload` section, and the two heatsinks
        when thermal.heatsink is on [kg]."""
        return sum(p[0] for p in payload_parts(self))

    def resonance_frequency(self) -> float:
        """Eq. 2.6: f = sqrt(K_s / (J_wing + J_hub + eta N^2 J_m)) / 2pi [Hz]."""
        g = wing_geometry(self)
        a = self.p["actuator"]
        J = g["J_flap"] + self.p["wing"]["hub_inertia"] + a["gear_efficiency"] * a["gear_ratio"] ** 2 * a["rotor_inertia"]
        return math.sqrt(a["spring_stiffness"] / J) / (2 * math.pi)


def payload_parts(v: Vehicle) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Point masses carried beyond the Table 6.1 vehicle as (mass [kg], body position [m], inertia
    about their own CoM (zero)): marker_count markers evenly spaced on a horizontal circle of
    marker_radius at marker_height, the tether at tether_height if attached, extra_mass at
    extra_height, all on the body axis through the CoM of the Table 6.1 vehicle; and, when
    thermal.heatsink is on, one heatsink of thermal.heatsink_mass_each on each motor, at
    (shaft_forward_offset, +-shaft_lateral_offset, motor_height) (sec. 3.6.5: 0.97 g per motor).
    The one path by which carried mass reaches the body's mass, CoM and inertia
    (engine_params.body_rigid) and flight_mass(). Parts with zero mass are left out."""
    pl, b = v.p["payload"], v.p["body"]
    out = []
    if v.p["thermal"]["heatsink"]:
        for side in (1.0, -1.0):
            out.append((v.p["thermal"]["heatsink_mass_each"],
                        np.array([b["shaft_forward_offset"], side * b["shaft_lateral_offset"], b["motor_height"]])))
    n = int(pl["marker_count"])
    for k in range(n):
        a = 2 * math.pi * k / n
        out.append((pl["marker_mass_each"], np.array([pl["marker_radius"] * math.cos(a),
                                                      pl["marker_radius"] * math.sin(a), pl["marker_height"]])))
    if pl["tether_attached"]:
        out.append((pl["tether_mass"], np.array([0.0, 0.0, pl["tether_height"]])))
    out.append((pl["extra_mass"], np.array([0.0, 0.0, pl["extra_height"]])))
    return [(float(m), c, np.zeros((3, 3))) for m, c in out if m > 0]


def beta_planform(r2_hat: float) -> tuple[float, float, float]:
    """Eq. 4.4-4.6: (r1_hat, p, q) of the beta-distribution planform for a given r2_hat."""
    r1 = 1.106 * r2_hat ** 1.366
    k = r1 * (1 - r1) / (r2_hat ** 2 - r1 ** 2) - 1
    return r1, r1 * k, (1 - r1) * k


def wing_geometry(v: Vehicle, n_strips: int | None = None, n_fine: int = 400) -> dict:
    """Spanwise strips and mass properties of one wing (wing coordinates: span from the shaft axis,
    chord from the pitch axis towards the trailing edge, normal)."""
    w = v.p["wing"]
    n = int(n_strips if n_strips is not None else w["n_strips"])
    R, dw, cbar, x0 = w["length"], w["offset"], w["mean_chord"], w["pitch_axis_fraction"]
    _, p, q = beta_planform(w["r2_hat"])

    def strips(m: int):  # equal strips, each with its exact area (the mass properties' fine grid)
        edges = np.linspace(0.0, 1.0, m + 1)
        area_frac = np.diff(betainc(p, q, edges))  # exact area of each strip
        dxi = 1.0 / m
        chord = cbar * area_frac / dxi
        r = dw + R * 0.5 * (edges[:-1] + edges[1:])
        return r, chord, np.full(m, R * dxi)

    def gauss_jacobi_strips(m: int):
        # the blade elements: Gauss-Jacobi nodes of the planform's own beta distribution, chord
        # c = cbar xi^(p-1) (1-xi)^(q-1) / B(p, q): a spanwise integral of f(r) c(r) dr is
        # sum f(r_j) c_j dr_j, exact for f a polynomial of degree 2m - 1 (the chord's endpoint
        # singularities, which cost equal strips their accuracy, are in the weight)
        x, wt = roots_jacobi(m, q - 1.0, p - 1.0)  # weight (1 - x)^(q-1) (1 + x)^(p-1) on [-1, 1]
        xi = 0.5 * (x + 1.0)
        W = wt / (2.0 ** (p + q - 1.0) * beta_fn(p, q))  # of the beta density on [0, 1]; sum 1
        pdf = xi ** (p - 1.0) * (1.0 - xi) ** (q - 1.0) / beta_fn(p, q)
        return dw + R * xi, cbar * pdf, R * W / pdf

    r, c, dr = gauss_jacobi_strips(n)
    # mass properties from a fine strip grid: uniform plate plus a line spar on the leading edge
    rf, cf, drf = strips(n_fine)
    area = np.sum(cf * drf)
    sig = w["plate_mass"] / area
    dm = sig * cf * drf
    a_le, b_te = -x0 * cf, (1 - x0) * cf
    z1 = sig * drf * (b_te ** 2 - a_le ** 2) / 2  # integral of zeta dm
    z2 = sig * drf * (b_te ** 3 - a_le ** 3) / 3  # integral of zeta^2 dm
    lam = w["spar_mass"] / R
    dms = lam * drf
    zs = -x0 * cf  # spar on the leading edge
    m = dm.sum() + dms.sum()
    S = np.sum(rf * dm) + np.sum(rf * dms)
    Z = z1.sum() + np.sum(zs * dms)
    Iss_o = z2.sum() + np.sum(zs ** 2 * dms)
    Icc_o = np.sum(rf ** 2 * dm) + np.sum(rf ** 2 * dms)
    Isc_o = -(np.sum(rf * z1) + np.sum(rf * zs * dms))
    com = np.array([S / m, Z / m, 0.0])
    I_o = np.array([[Iss_o, Isc_o, 0.0], [Isc_o, Icc_o, 0.0], [0.0, 0.0, Iss_o + Icc_o]])
    I_c = I_o - m * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
    return {
        "strip_r": r, "strip_chord": c, "strip_dr": dr, "area": area, "mass": m, "com": com,
        "inertia_com": I_c, "J_flap": Icc_o + 0.0,  # about the shaft axis at phi = 0 (normal x span plane)
        "J_pitch": Iss_o, "p": p, "q": q,
    }
