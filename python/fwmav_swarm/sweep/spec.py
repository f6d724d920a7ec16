"""Sweep files: a base scenario, the parameters to vary (by dotted key path into the scenario) and the
seeds, validated into a `Sweep` and expanded into one `Point` per run (docs/sweeps.md).

    from fwmav_swarm.sweep.spec import load_sweep
    sw = load_sweep("scenarios/sweeps/heatsink_vs_swarm_size.yaml")
    for p in sw.points(): p.run_id, p.parameters, p.seed, p.scenario   # a validated Scenario per run

Errors raise `SweepFileError` (a `ScenarioError`): one line per problem, `FILE: KEY.PATH: message`,
all problems of the file together; every run's scenario is built and validated up front, so a value
the scenario schema rejects is reported against the sweep key that produced it before anything runs.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..files import read_yaml
from ..pollination.recording import SUMMARY_KEYS
from ..pollination.scenario import OVERRIDE_ALIASES, PACKAGE_SCENARIOS, REPO_SCENARIOS, Scenario, ScenarioError, resolve_scenario_path, scenario_from_dict

TOP_KEYS = ("name", "description", "scenario", "set", "grid", "list", "random", "seeds", "metrics", "plot",
            "retries", "keep_outputs", "timeout_s")
DISTRIBUTIONS = {
    "uniform": "[low, high]: a float drawn uniformly",
    "log_uniform": "[low, high] with 0 < low: a float whose logarithm is uniform",
    "integers": "[low, high]: an integer drawn uniformly, both ends included",
    "choice": "[a, b, ...]: one of the values, equally likely",
}
# summary.json numbers a sweep can plot besides SUMMARY_KEYS (written by pollination.run.run as extras)
EXTRA_METRICS = ("loop_realtime_factor", "vehicle_substeps_per_s", "time_on_hive_s", "allocator.sorties",
                 "allocator.hot_returns", "allocator.landings", "allocator.flowers_given_up")
NON_NUMERIC = ("scenario", "seed", "fwmav_swarm_version", "created_utc")
METRICS = tuple(k for k in SUMMARY_KEYS if k not in NON_NUMERIC) + EXTRA_METRICS
DEFAULT_METRICS = ("flowers_pollinated_per_min", "peak_case_temp_c")
RESERVED = {"simulation.seed": "give the seeds under `seeds:`",
            "simulation.threads": "set it once under `set:` (Ray reserves that many CPUs per run)"}


class SweepFileError(ScenarioError):
    """A sweep file is missing, malformed or names values the scenario rejects (`.file`, `.errors`)."""


@dataclass(frozen=True)
class Point:
    """One run: the varied parameters (dotted key -> value), the seed, and its validated scenario."""
    parameters: dict
    seed: int
    scenario: Scenario = field(repr=False, compare=False)

    @property
    def run_id(self) -> str:
        return run_key(self.parameters, self.seed)


@dataclass(frozen=True)
class Sweep:
    name: str
    description: str
    source_path: str
    base_path: str                 # resolved base scenario file
    fixed: dict                    # `set:` overrides (every run)
    grid: dict                     # key -> list of values
    listed: tuple                  # tuple of dicts (explicit points)
    random_samples: tuple          # tuple of dicts (drawn values)
    seeds: tuple
    metrics: tuple
    plot_x: str | None
    retries: int
    keep_outputs: bool
    timeout_s: float | None        # [s] wall time a run may take before it is stopped and failed; None = no limit
    threads: int                   # engine threads per run (= CPUs Ray reserves per run)
    fingerprint: str               # base scenario + fixed overrides: runs of another base never mix
    _points: tuple = field(default=(), repr=False)

    @property
    def varied(self) -> list[str]:
        """Varied parameter keys in file order: grid, list, random."""
        keys = list(self.grid)
        for part in (self.listed, self.random_samples):
            if part:
                keys += [k for k in part[0] if k not in keys]
        return keys

    def points(self) -> list[Point]:
        return list(self._points)


def canonical(v: Any) -> Any:
    """Plain JSON types (tuples -> lists, numpy scalars -> Python) so equal values key equally."""
    if isinstance(v, dict):
        return {str(k): canonical(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [canonical(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return int(f) if f.is_integer() and abs(f) < 2**53 else f
    return v


def run_key(parameters: dict, seed: int) -> str:
    """Stable id of a run from its parameters and seed (resume matches runs by it)."""
    text = json.dumps({"parameters": canonical(parameters), "seed": int(seed)}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _show(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


class _Errors:
    def __init__(self):
        self.items: list[tuple[str, str]] = []

    def add(self, key: str, msg: str):
        if (key, msg) not in self.items:
            self.items.append((key, msg))


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _key_path(k, where: str, err: _Errors) -> str | None:
    if not isinstance(k, str) or not k or any(not p for p in k.split(".")):
        err.add(where, f"expected a dotted scenario key path such as swarm.n_vehicles, got {_show(k)}")
        return None
    k = OVERRIDE_ALIASES.get(k, k)
    if k in RESERVED:
        err.add(f"{where}", f"{k} cannot be varied here: {RESERVED[k]}")
        return None
    return k


def _parse_seeds(raw, err: _Errors, default: int) -> tuple:
    if raw is None:
        return (int(default),)
    if isinstance(raw, dict):
        unknown = set(raw) - {"start", "count"}
        if unknown or not _is_int(raw.get("count")) or raw["count"] < 1 or not _is_int(raw.get("start", 0)) \
                or raw.get("start", 0) < 0:
            err.add("seeds", f"expected a list of integers >= 0 or {{start: S >= 0, count: N >= 1}}, got {_show(raw)}")
            return ()
        return tuple(range(raw.get("start", 0), raw.get("start", 0) + raw["count"]))
    if not isinstance(raw, list) or not raw:
        err.add("seeds", f"expected a non-empty list of integers >= 0 or {{start: S, count: N}}, got {_show(raw)}")
        return ()
    bad = [s for s in raw if not _is_int(s) or not 0 <= s < 2**32]
    if bad:
        err.add("seeds", f"seeds must be integers in [0, 2^32 - 1]; not allowed: {_show(bad)}")
        return ()
    if len(set(raw)) != len(raw):
        err.add("seeds", f"seeds repeat: {_show(raw)}")
        return ()
    return tuple(raw)


def _parse_grid(raw, err: _Errors) -> dict:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        err.add("grid", f"expected a mapping of scenario key path -> list of values, got {_show(raw)}")
        return {}
    out = {}
    for k, vals in raw.items():
        key = _key_path(k, f"grid.{k}", err)
        if key is None:
            continue
        if not isinstance(vals, list) or not vals:
            err.add(f"grid.{k}", f"expected a non-empty list of values, got {_show(vals)}")
            continue
        out[key] = [canonical(v) for v in vals]
        if len({json.dumps(v, sort_keys=True) for v in out[key]}) != len(vals):
            err.add(f"grid.{k}", f"values repeat: {_show(vals)}")
    return out


def _parse_list(raw, err: _Errors) -> tuple:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        err.add("list", f"expected a list of mappings (scenario key path -> value), got {_show(raw)}")
        return ()
    out, keys0 = [], None
    for i, item in enumerate(raw):
        if not isinstance(item, dict) or not item:
            err.add(f"list.{i}", f"expected a non-empty mapping of scenario key path -> value, got {_show(item)}")
            continue
        pt = {}
        for k, v in item.items():
            key = _key_path(k, f"list.{i}.{k}", err)
            if key is not None:
                pt[key] = canonical(v)
        if keys0 is None:
            keys0 = list(pt)
        elif set(pt) != set(keys0):
            err.add(f"list.{i}", f"every list point must set the same keys (so that each is a column); "
                                 f"list.0 sets {', '.join(keys0)}, this one {', '.join(pt)}")
        out.append(pt)
    return tuple(out)


def _parse_random(raw, err: _Errors) -> tuple:
    if raw is None:
        return ()
    if not isinstance(raw, dict):
        err.add("random", f"expected {{samples: N, seed: S, parameters: {{key: {{uniform: [lo, hi]}}}}}}, got {_show(raw)}")
        return ()
    for k in set(raw) - {"samples", "seed", "parameters"}:
        err.add(f"random.{k}", "unknown key; allowed: samples, seed, parameters")
    n, seed, params = raw.get("samples"), raw.get("seed", 0), raw.get("parameters")
    ok = True
    if not _is_int(n) or n < 1:
        err.add("random.samples", f"expected an integer >= 1, got {_show(n)}")
        ok = False
    if not _is_int(seed) or seed < 0:
        err.add("random.seed", f"expected an integer >= 0, got {_show(seed)}")
        ok = False
    if not isinstance(params, dict) or not params:
        err.add("random.parameters", "expected a non-empty mapping of scenario key path -> distribution "
                                     f"({'; '.join(f'{d}: {t}' for d, t in DISTRIBUTIONS.items())})")
        return ()
    dists = {}
    for k, d in params.items():
        where = f"random.parameters.{k}"
        key = _key_path(k, where, err)
        if key is None:
            ok = False
            continue
        if not isinstance(d, dict) or len(d) != 1 or next(iter(d)) not in DISTRIBUTIONS:
            err.add(where, f"expected one of {', '.join(f'{{{n}: {t}}}' for n, t in DISTRIBUTIONS.items())}; got {_show(d)}")
            ok = False
            continue
        kind, arg = next(iter(d.items()))
        w = f"{where}.{kind}"
        if kind == "choice":
            if not isinstance(arg, list) or not arg:
                err.add(w, f"expected a non-empty list of values, got {_show(arg)}")
                ok = False
                continue
        else:
            num = (lambda x: _is_int(x)) if kind == "integers" else \
                  (lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x))
            if not isinstance(arg, list) or len(arg) != 2 or not all(num(x) for x in arg) or arg[0] > arg[1]:
                err.add(w, f"expected {DISTRIBUTIONS[kind]} ({'integers' if kind == 'integers' else 'numbers'}, "
                           f"low <= high), got {_show(arg)}")
                ok = False
                continue
            if kind == "log_uniform" and arg[0] <= 0:
                err.add(w, f"low must be > 0 for a log-uniform draw, got {arg[0]!r}")
                ok = False
                continue
        dists[key] = (kind, arg)
    if not ok:
        return ()
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(n):
        s = {}
        for key, (kind, arg) in dists.items():
            if kind == "uniform":
                s[key] = float(rng.uniform(arg[0], arg[1]))
            elif kind == "log_uniform":
                s[key] = float(math.exp(rng.uniform(math.log(arg[0]), math.log(arg[1]))))
            elif kind == "integers":
                s[key] = int(rng.integers(arg[0], arg[1], endpoint=True))
            else:
                s[key] = canonical(arg[int(rng.integers(len(arg)))])
        samples.append(s)
    return tuple(samples)


def _origin(err_key: str, origins: dict[str, str]) -> str:
    """The sweep key that set the scenario key in a scenario error (or one of its parents/children)."""
    for k, where in origins.items():
        if err_key == k or err_key.startswith(k + ".") or k.startswith(err_key + "."):
            return where
    return "scenario"


def shipped_sweeps() -> list[str]:
    return sorted({p.stem for d in (PACKAGE_SCENARIOS, REPO_SCENARIOS) for p in (d / "sweeps").glob("*.yaml")})


def resolve_sweep_path(path_or_name: str | Path) -> Path:
    """A path to an existing file, or a shipped sweep name (scenarios/sweeps/NAME.yaml)."""
    p = Path(path_or_name)
    if p.is_file() or p.parent != Path("."):
        return p
    stem = p.name[:-5] if p.name.endswith(".yaml") else p.name
    for d in (PACKAGE_SCENARIOS, REPO_SCENARIOS):
        if (d / "sweeps" / f"{stem}.yaml").is_file():
            return d / "sweeps" / f"{stem}.yaml"
    return p


def load_sweep(path: str | Path, overrides: dict | None = None) -> Sweep:
    """Reads and validates a sweep file (a path or a shipped sweep name) and every run's scenario;
    raises SweepFileError. overrides (`sweep --set KEY=VALUE`): added to the file's `set:` (replacing
    the same key there), validated like it."""
    path = resolve_sweep_path(path)
    src = str(path)
    hint = f"; give a path to a YAML file or a shipped sweep: {', '.join(shipped_sweeps()) or '(none found)'}"
    _, raw = read_yaml(path, lambda m: SweepFileError(src, [("", m + (hint if m.startswith("cannot read") else ""))]))
    if not isinstance(raw, dict):
        raise SweepFileError(src, [("", f"expected a mapping with the keys {', '.join(TOP_KEYS)}, got {_show(raw)}")])
    if overrides:
        base_set = raw.get("set") or {}
        if not isinstance(base_set, dict):
            raise SweepFileError(src, [("set", f"expected a mapping of key paths to values, got {_show(base_set)}")])
        raw = dict(raw, set={**base_set, **{str(k): v for k, v in overrides.items()}})
    return sweep_from_dict(raw, source_path=src)


def sweep_from_dict(raw: dict, source_path: str = "<dict>") -> Sweep:
    err = _Errors()
    for k in raw:
        if k not in TOP_KEYS:
            err.add(str(k), f"unknown key; allowed: {', '.join(TOP_KEYS)}")
    base_dir = Path(source_path).resolve().parent if source_path != "<dict>" else Path.cwd()
    name = raw.get("name", Path(source_path).stem if source_path != "<dict>" else "sweep")
    if not isinstance(name, str) or not name or "/" in name:
        err.add("name", f"expected a non-empty string without '/', got {_show(name)}")
    description = raw.get("description", "")
    if not isinstance(description, str):
        err.add("description", f"expected a string, got {_show(description)}")
    # base scenario: a path relative to the sweep file, else a shipped name
    base = raw.get("scenario")
    base_path = None
    if not isinstance(base, str) or not base:
        err.add("scenario", "required: the base scenario, a shipped name (pollination, hover, ...) or a path "
                            "relative to the sweep file")
    else:
        cand = base_dir / base
        try:
            base_path = cand if cand.is_file() else resolve_scenario_path(base)
        except ScenarioError as e:
            err.add("scenario", f"{base!r}: {e.errors[0][1]}")
    fixed = raw.get("set") or {}
    if not isinstance(fixed, dict):
        err.add("set", f"expected a mapping of scenario key path -> value, got {_show(fixed)}")
        fixed = {}
    fixed_ok = {}
    for k, v in fixed.items():
        if not isinstance(k, str) or not k:
            err.add(f"set.{k}", "expected a dotted scenario key path")
            continue
        k2 = OVERRIDE_ALIASES.get(k, k)
        if k2 == "simulation.seed":
            err.add(f"set.{k}", RESERVED[k2].replace("give", "seeds are given under `seeds:`;"))
            continue
        fixed_ok[k2] = canonical(v)
    threads = fixed_ok.setdefault("simulation.threads", 1)
    if not _is_int(threads) or threads < 1:
        err.add("set.simulation.threads", f"engine threads per run: an integer >= 1 (Ray reserves that many CPUs "
                                          f"per run; 0 = all cores is not allowed in a sweep), got {_show(threads)}")
        threads = 1
    grid = _parse_grid(raw.get("grid"), err)
    listed = _parse_list(raw.get("list"), err)
    samples = _parse_random(raw.get("random"), err)
    parts = {"grid": list(grid), "list": list(listed[0]) if listed else [], "random": list(samples[0]) if samples else []}
    origins: dict[str, str] = {k: f"set.{k}" for k in fixed_ok}
    for part, keys in parts.items():
        for k in keys:
            if k in origins:
                err.add(f"{part}.{k}", f"{k} is already given by {origins[k]}; a key may appear in one place only")
            origins.setdefault(k, f"{part}.{k}" if part != "random" else f"random.parameters.{k}")
    retries = raw.get("retries", 2)
    if not _is_int(retries) or not 0 <= retries <= 100:
        err.add("retries", f"expected an integer in [0, 100] (attempts after the first failure), got {_show(retries)}")
        retries = 0
    timeout = raw.get("timeout_s")
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                or not math.isfinite(timeout) or timeout <= 0):
        err.add("timeout_s", f"expected a wall-clock time in seconds > 0, or null (no limit), got {_show(timeout)}")
        timeout = None
    keep = raw.get("keep_outputs", False)
    if not isinstance(keep, bool):
        err.add("keep_outputs", f"expected true | false, got {_show(keep)}")
        keep = False
    metrics = raw.get("metrics", list(DEFAULT_METRICS))
    if isinstance(metrics, str):
        metrics = [metrics]
    if not isinstance(metrics, list) or not metrics or any(m not in METRICS for m in metrics):
        bad = [m for m in metrics if m not in METRICS] if isinstance(metrics, list) else metrics
        err.add("metrics", f"expected a non-empty list of summary.json numbers; not known: {_show(bad)}; "
                           f"allowed: {', '.join(METRICS)}")
        metrics = list(DEFAULT_METRICS)
    varied = list(dict.fromkeys(parts["grid"] + parts["list"] + parts["random"]))
    plot = raw.get("plot") or {}
    plot_x = None
    if not isinstance(plot, dict) or set(plot) - {"x"}:
        err.add("plot", f"expected {{x: KEY}} with KEY one of the varied parameters, got {_show(plot)}")
    elif "x" in plot:
        plot_x = OVERRIDE_ALIASES.get(plot["x"], plot["x"])
        if plot_x not in varied:
            err.add("plot.x", f"{plot_x!r} is not a varied parameter; varied: {', '.join(varied) or '(none)'}")
    # the runs: grid x list x random x seeds, each scenario validated now
    raw_base = None
    if base_path is not None:
        try:
            raw_base = yaml.safe_load(Path(base_path).read_text()) or {}
        except (OSError, yaml.YAMLError) as e:
            err.add("scenario", f"{base_path}: cannot be read as YAML: {e}")
    if err.items or raw_base is None:
        raise SweepFileError(source_path, err.items or [("scenario", "no base scenario")])
    default_seed = int((raw_base.get("simulation") or {}).get("seed", 0)) if isinstance(raw_base, dict) else 0
    seeds = _parse_seeds(raw.get("seeds"), err, default_seed)
    if err.items:
        raise SweepFileError(source_path, err.items)
    combos = [dict(zip(grid, vals)) for vals in itertools.product(*grid.values())] if grid else [{}]
    combos = [{**g, **l} for g in combos for l in (listed or ({},))]
    combos = [{**c, **r} for c in combos for r in (samples or ({},))]
    points, seen = [], set()
    fingerprint = None
    for params in combos:
        for seed in seeds:
            over = {**fixed_ok, **params, "simulation.seed": seed}
            try:
                scn = scenario_from_dict(raw_base, over, source_path=str(base_path), default_name=Path(base_path).stem)
            except ScenarioError as e:
                for k, m in e.errors:
                    o = _origin(k, origins)
                    err.add(o, f"the scenario {Path(base_path).name} rejects {k} = "
                               f"{_show(over.get(k, params.get(o.split('.', 1)[-1])))}: {m}")
                continue
            if fingerprint is None:
                base_only = scenario_from_dict(raw_base, fixed_ok, source_path=str(base_path),
                                               default_name=Path(base_path).stem)
                fingerprint = hashlib.sha1(base_only.to_yaml().encode()).hexdigest()[:16]
            pt = Point(params, int(seed), scn)
            if pt.run_id in seen:
                err.add("list" if listed else "random", f"two runs have the same parameters and seed: {params}, seed {seed}")
                continue
            seen.add(pt.run_id)
            points.append(pt)
    if err.items:
        raise SweepFileError(source_path, err.items)
    return Sweep(name=name, description=description, source_path=source_path, base_path=str(base_path),
                 fixed=fixed_ok, grid=grid, listed=listed, random_samples=samples, seeds=seeds,
                 metrics=tuple(metrics), plot_x=plot_x or (varied[0] if varied else None), retries=retries,
                 keep_outputs=keep, timeout_s=float(timeout) if timeout is not None else None, threads=int(threads), fingerprint=fingerprint or "", _points=tuple(points))
