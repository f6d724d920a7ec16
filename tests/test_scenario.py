"""Scenario files: the schema, its error messages, overrides, the shipped scenarios and their docs."""
import dataclasses
import os
from pathlib import Path

import pytest
import yaml

import fwmav_swarm as fs
from fwmav_swarm.pollination import scenario as S
from fwmav_swarm.pollination.scenario import ScenarioError, load_scenario, scenario_from_dict

REPO = Path(__file__).resolve().parents[1]
SHIPPED = ("pollination", "hover", "orchard_wind", "large_field")


def write(tmp_path, data, name="scn.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return p


def errors_of(excinfo):
    return dict(excinfo.value.errors)


# ---------------------------------------------------------------------------------------------- shipped files
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenarios_load_by_name_from_any_directory(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    s = load_scenario(name)
    assert s.name == name
    assert Path(s.source_path).is_file() and s.source_text
    assert Path(s.vehicle_path).is_file()
    assert s.substeps >= 1 and 0 < s.dt <= 2e-3
    from fwmav_swarm.pollination.task import generate_flowers, initial_positions
    f = generate_flowers(s)
    assert f.n == len(s.flowers.explicit) + sum(
        p.n_rows * p.plants_per_row * p.flowers_per_plant if p.shape == "rows" else p.count for p in s.flowers.patches)
    p = initial_positions(s, 0.1525)
    assert p.shape == (s.swarm.n_vehicles, 3)


@pytest.mark.parametrize("name", SHIPPED)
def test_repository_files_match_the_installed_ones(name):
    repo = REPO / "scenarios" / f"{name}.yaml"
    assert repo.is_file()
    s_repo = load_scenario(repo)
    s_named = load_scenario(name)
    assert s_repo.to_dict() == s_named.to_dict(), "reinstall: the installed scenario differs from scenarios/"


def test_shipped_scenarios_meet_the_issue():
    from fwmav_swarm.pollination.task import generate_flowers
    p = load_scenario("pollination")
    f = generate_flowers(p)
    assert p.swarm.n_vehicles >= 20 and f.n >= 100 and len(set(f.species)) >= 2 and len(p.hives) == 1
    assert load_scenario("hover").swarm.n_vehicles == 1
    o = load_scenario("orchard_wind")
    assert any(pt.shape == "rows" for pt in o.flowers.patches)
    assert o.world.wind.gusts.enabled
    assert load_scenario("large_field").swarm.n_vehicles >= 200
    assert S.DEFAULT_SCENARIO == "pollination"


def test_scenario_is_frozen_and_round_trips():
    s = load_scenario("orchard_wind")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.swarm.n_vehicles = 3
    again = scenario_from_dict(s.to_dict())
    assert again.to_dict() == s.to_dict()
    assert yaml.safe_load(s.to_yaml()) == s.to_dict()


def test_defaults_fill_an_empty_file(tmp_path):
    s = load_scenario(write(tmp_path, ""))
    assert s.name == "scn"
    assert s.swarm.n_vehicles == 20 and s.simulation.control_rate_hz == 23.0
    assert s.substeps == 145 and s.dt == pytest.approx(1 / (23 * 145), rel=1e-15) and s.dt == fs.DEFAULT_DT
    assert s.control_dt == pytest.approx(1 / 23, rel=1e-15)   # a control period is one wing beat
    assert s.record_every == 2                       # 10 Hz from 23 Hz control
    assert s.variation_seed == s.simulation.seed


def test_substeps_make_a_control_period_whole_substeps_no_longer_than_dt_s(tmp_path):
    # dt_s is the largest substep: the period is ceil(1 / (rate dt_s)) substeps of exactly 1 / (rate substeps)
    for dt_s, rate, n in [(3e-4, 23.0, 145), (2e-4, 23.0, 218), (5e-4, 100.0, 20), (1e-3, 50.0, 20)]:
        s = load_scenario(write(tmp_path, {"simulation": {"dt_s": dt_s, "control_rate_hz": rate}}))
        assert s.substeps == n and s.dt <= dt_s and s.substeps * s.dt == pytest.approx(1 / rate, rel=1e-14), dt_s
    s = load_scenario(write(tmp_path, {"simulation": {"substeps": 100}}))
    assert s.substeps == 100 and s.dt == pytest.approx(1 / 2300, rel=1e-15)


# ---------------------------------------------------------------------------------------------- errors
def test_unknown_key_names_file_key_and_allowed(tmp_path):
    p = write(tmp_path, {"swarm": {"n_vehicle": 3}})
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    msg = str(e.value)
    assert str(p) in msg and "swarm.n_vehicle" in msg and "allowed" in msg and "n_vehicles" in msg
    assert e.value.file == str(p)


def test_wrong_types_and_ranges_all_reported_together(tmp_path):
    p = write(tmp_path, {
        "swarm": {"n_vehicles": 0, "heatsink": "yes"},
        "simulation": {"seed": True, "duration_s": "long"},
        "world": {"field_size_m": [10.0], "wind": {"steady_mps": [0, 0, 99]}},
        "flowers": {"patches": [{"shape": "star", "count": 3}]},
        "output": {"format": "parquet"},
    })
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    err = errors_of(e)
    assert "out of range" in err["swarm.n_vehicles"] and "[1, 10000]" in err["swarm.n_vehicles"]
    assert "true | false" in err["swarm.heatsink"]
    assert "integer" in err["simulation.seed"]                    # booleans are not integers
    assert "number" in err["simulation.duration_s"]
    assert "list of 2" in err["world.field_size_m"]
    assert "[-10, 10]" in err["world.wind.steady_mps.2"]
    assert "disc, rect, rows" in err["flowers.patches.0.shape"]
    assert "hdf5" in err["output.format"]
    for k in err:
        assert f"{p}: {k}:" in str(e.value)


def test_cross_checks_name_their_keys(tmp_path):
    p = write(tmp_path, {
        "flowers": {"species": [{"name": "a"}], "patches": [{"species": ["b"], "count": 2, "center_m": [50, 5]}]},
        "hives": [{"position_m": [5, 5], "radius_m": 0.2}],
        "swarm": {"n_vehicles": 30},
        "control": {"policy": "not a policy", "allocator": {"return_case_c": 50, "resume_case_c": 60}},
        "output": {"recording_rate_hz": 100},
        "simulation": {"duration_s": 0.01},
    })
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    err = errors_of(e)
    assert "unknown species 'b'" in err["flowers.patches.0.species.0"] and "allowed: a" in err["flowers.patches.0.species.0"]
    assert "outside the field" in err["flowers.patches.0.center_m"]
    assert "hold only" in err["swarm.placement"]
    assert "baseline" in err["control.policy"]
    assert "below return_case_c" in err["control.allocator.resume_case_c"]
    assert "<= simulation.control_rate_hz" in err["output.recording_rate_hz"]
    assert "shorter than one control period" in err["simulation.duration_s"]


def test_bad_yaml_and_missing_files(tmp_path):
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(write(tmp_path, "world: [1, 2"))
    with pytest.raises(ScenarioError, match="top level"):
        load_scenario(write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(ScenarioError, match="shipped scenarios: .*pollination"):
        load_scenario("no_such_scenario")


def test_free_form_control_blocks_are_type_checked(tmp_path):
    ok = load_scenario(write(tmp_path, {"control": {"pid": {"z_p": 0.05, "roll_d": 1e-4}, "sensing": {"mocap_rate": 100, "imu_enabled": True}}}))
    assert ok.control.pid == {"z_p": 0.05, "roll_d": 1e-4}
    with pytest.raises(ScenarioError) as e:
        load_scenario(write(tmp_path, {"control": {"pid": {"z_p": {"a": 1}, "bad name": 1}, "policy": "my.module:make_policy"}}))
    err = errors_of(e)
    assert "control.pid.z_p" in err and "control.pid.bad name" in err
    assert "control.policy" not in err                            # a policy reference is fine


def test_vehicle_file_relative_to_the_scenario(tmp_path):
    (tmp_path / "veh").mkdir()
    (tmp_path / "veh" / "light.yaml").write_text("name: light\nbase: thesis_3g2\n")
    s = load_scenario(write(tmp_path, {"swarm": {"vehicle": "veh/light.yaml", "heatsink": True},
                                       "world": {"air_density_kg_m3": 1.0, "ambient_temperature_c": 10.0}}))
    assert s.vehicle_path == str((tmp_path / "veh" / "light.yaml").resolve())
    v = s.load_vehicle()
    assert v.name == "light" and v.p["thermal"]["heatsink"] is True
    assert v.p["environment"]["air_density"] == 1.0 and v.p["environment"]["ambient_temperature"] == 10.0
    with pytest.raises(ScenarioError) as e:
        load_scenario(write(tmp_path, {"swarm": {"vehicle": "nope.yaml"}}))
    assert "swarm.vehicle" in errors_of(e)


# ---------------------------------------------------------------------------------------------- overrides
def test_overrides_dotted_aliases_and_strings():
    base = load_scenario("pollination")
    s = load_scenario("pollination", {"seed": "7", "duration": 12.5, "world.wind.gusts.enabled": "true",
                                      "flowers.patches.0.count": 10, "output.out_dir": "runs/x"})
    assert s.simulation.seed == 7 and s.simulation.duration_s == 12.5
    assert s.world.wind.gusts.enabled is True
    assert s.flowers.patches[0].count == 10
    assert s.output.out_dir == "runs/x"
    assert s.variation_seed == 7                                  # variation follows the master seed
    assert load_scenario("pollination").to_dict() == base.to_dict()   # the file itself is untouched


def test_overrides_validated_like_the_file():
    with pytest.raises(ScenarioError) as e:
        load_scenario("pollination", {"seed": -1, "swarm.n_vehicle": 3, "simulation.duration_s": "soon",
                                      "flowers.patches.9.count": 1})
    err = errors_of(e)
    assert "out of range" in err["simulation.seed"]
    assert "unknown key" in err["swarm.n_vehicle"]
    assert "number" in err["simulation.duration_s"]
    assert any("list index" in m for m in err.values())
    assert "pollination.yaml" in e.value.file


def test_docs_list_every_key():
    text = (REPO / "docs" / "scenarios.md").read_text()
    missing = [k for k, *_ in S.schema_rows() if f"`{k}`" not in text]
    assert not missing, f"docs/scenarios.md lacks keys: {missing} (python -m fwmav_swarm.pollination.scenario prints the table)"
    for k, typ, unit, default, allowed, doc in S.schema_rows():
        if typ not in ("mapping", "list of mappings"):
            assert unit and doc, k                                # every key has a unit (or '-') and a meaning


def test_controller_config_maps_names_onto_the_controllers(tmp_path):
    pytest.importorskip("fwmav_swarm.control.pid")
    s = load_scenario(write(tmp_path, {"control": {"pid": {"z_p": 0.07}, "sensing": {"mocap_rate": 100.0, "imu_enabled": True}}}))
    gains, mocap, imu = S.controller_config(s)
    assert gains.z_p == 0.07 and mocap.rate == 100.0 and imu.enabled is True
    bad = load_scenario(write(tmp_path, {"control": {"pid": {"zp": 1.0}, "sensing": {"gps_rate": 1.0}}}))
    with pytest.raises(ScenarioError) as e:
        S.controller_config(bad)
    err = errors_of(e)
    assert "z_p" in err["control.pid.zp"] and "control.sensing.gps_rate" in err
