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

The package: `schema` (the dataclasses and `_f`), `validator` (generic type/range checks),
`loader` (files, overrides, cross-checks, `controller_config`), `docs` (the generated key table).
"""
from __future__ import annotations

from .docs import schema_markdown, schema_rows
from .loader import (DEFAULT_SCENARIO, OVERRIDE_ALIASES, PACKAGE_SCENARIOS, REPO_SCENARIOS, controller_config,
                     hex_spots, load_scenario, parse_override, resolve_scenario_path, scenario_from_dict,
                     shipped_scenarios)
from .schema import (Allocator, Control, EnvCfg, Flowers, FlowerSpec, Ground, Gusts, Hive, Output, Patch, Placement,
                     Reward, Scenario, ScenarioError, Simulation, Species, SwarmCfg, Task, Turbulence, Variation,
                     Wind, World)

__all__ = ["DEFAULT_SCENARIO", "OVERRIDE_ALIASES", "PACKAGE_SCENARIOS", "REPO_SCENARIOS", "Allocator", "Control",
           "EnvCfg", "FlowerSpec", "Flowers", "Ground", "Gusts", "Hive", "Output", "Patch", "Placement", "Reward",
           "Scenario", "ScenarioError", "Simulation", "Species", "SwarmCfg", "Task", "Turbulence", "Variation", "Wind",
           "World", "controller_config", "hex_spots", "load_scenario", "parse_override", "resolve_scenario_path",
           "scenario_from_dict", "schema_markdown", "schema_rows", "shipped_scenarios"]
