"""The default vehicle file: units, sources and the thesis's numbers."""
import math

import numpy as np
import pytest
import yaml

import fwmav_swarm as fs
from fwmav_swarm import effects
from fwmav_swarm.engine_params import body_rigid, to_engine_params
from fwmav_swarm.vehicle import resolve_vehicle_path


def test_every_parameter_has_unit_and_source():
    raw = yaml.safe_load(open(resolve_vehicle_path("thesis_3g2")))
    n = 0
    for sec, entries in raw.items():
        if sec in ("name", "description", "effects"):
            continue
        for k, e in entries.items():
            assert set(e) == {"value", "unit", "source"}, (sec, k)
            assert e["source"].strip(), (sec, k)
            n += 1
    assert n > 50


def test_thesis_table_6_1_values_in_si():
    v = fs.Vehicle.load("thesis_3g2")
    assert v.p["body"]["total_mass"] == pytest.approx(3.2e-3)
    assert v.p["wing"]["length"] == pytest.approx(0.070)
    assert v.p["wing"]["offset"] == pytest.approx(0.035)
    assert v.p["actuator"]["spring_stiffness"] == pytest.approx(0.018)
    assert v.p["body"]["inertia_diag"] == pytest.approx([1.5e-6, 0.45e-6, 1.13e-6])
    assert v.p["flexure"]["stopper_angle"] == pytest.approx(math.pi / 4)


def test_mass_adds_up_to_3g2():
    v = fs.Vehicle.load("thesis_3g2")
    P = to_engine_params(v)
    assert P.body_mass + 2 * P.wing_mass == pytest.approx(3.2e-3, rel=1e-12)
    # CoM of the complete vehicle at rest is the body-frame origin (Table 6.1 geometry)
    g = fs.wing_geometry(v)
    z_w = v.p["body"]["hinge_height"] - g["com"][1]
    com_z = (P.body_mass * P.body_com[2] + 2 * P.wing_mass * z_w) / 3.2e-3
    assert abs(com_z) < 1e-12
    v.p["dampers"]["enabled"] = False
    P2 = to_engine_params(v)
    assert P2.body_mass + 2 * P2.wing_mass == pytest.approx(3.2e-3 - 1.26e-3, rel=1e-12)


def test_dampers_raise_pitch_inertia():
    v = fs.Vehicle.load("thesis_3g2")
    g = fs.wing_geometry(v)
    _, _, I_on = body_rigid(v, g)
    v.p["dampers"]["enabled"] = False
    _, _, I_off = body_rigid(v, g)
    assert I_on[1, 1] > 10 * I_off[1, 1]


def test_resonance_eq_2_6_near_23hz():
    f = fs.Vehicle.load("thesis_3g2").resonance_frequency()
    assert 21.0 < f < 25.0


def test_baseline_has_every_effect_off():
    v = fs.Vehicle.load("baseline")
    P = to_engine_params(v)
    assert sum(P.effects_on) == 0
    d = to_engine_params(fs.Vehicle.load("thesis_3g2"))
    on = [e.name for e in effects.EFFECTS if d.effects_on[e.index]]
    assert on == ["winding_temp_coeff", "bushing_friction_heat", "speed_dependent_convection"]


def test_effect_library_complete():
    names = [e.name for e in effects.EFFECTS]
    assert len(names) >= 8 and len(set(names)) == len(names)
    assert sorted(e.index for e in effects.EFFECTS) == list(range(len(names)))
    for e in effects.EFFECTS:
        d = e.as_dict()
        assert d["description"] and d["experiments"] and d["params"]
        for p in d["params"]:
            lo, hi = p["range"]
            assert lo <= p["typical"] <= hi


@pytest.mark.parametrize("name", [e.name for e in effects.EFFECTS])
def test_each_effect_changes_the_simulation(name):
    """Switching an effect on must change some output: no effect is a dead switch."""
    base = fs.Vehicle.load("baseline")
    on = base.copy()
    params = [0.3, 5.0] if name == "spring_deflection_limit" else None  # limit inside this stroke
    on.set_effect(name, True, params)
    s = fs.Swarm([base, on], mode="bench")
    s.set_drive(vpp=2.4, vb=2.5, freq=22.0)
    s.T_winding[:] = 60.0
    s.step(int(0.3 / s.dt))
    a = np.concatenate([s.theta[0], s.phi[0], s.lc_force[0], s.T_case[0], s.T_winding[0]])
    b = np.concatenate([s.theta[1], s.phi[1], s.lc_force[1], s.T_case[1], s.T_winding[1]])
    assert np.max(np.abs(a - b)) > 1e-9 * np.max(np.abs(a)), name
