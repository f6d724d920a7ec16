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


def test_heatsink_mass_sits_on_each_motor_when_fitted():
    """Sec. 3.6.5: 0.97 g of copper per motor. Fitted, the two heatsinks are point masses at the motors
    (x = shaft_forward_offset, y = +-shaft_lateral_offset, z = motor_height): the body gains 1.94 g,
    its CoM moves to the mass-weighted mean and its inertia follows the parallel-axis theorem."""
    v0 = fs.Vehicle.load("thesis_3g2")
    v1 = v0.copy()
    v1.p["thermal"]["heatsink"] = True
    assert v0.flight_mass() == pytest.approx(3.2e-3, rel=1e-12)
    assert v1.flight_mass() == pytest.approx(3.2e-3 + 2 * 0.97e-3, rel=1e-12)
    P0, P1 = to_engine_params(v0), to_engine_params(v1)
    m0, c0 = P0.body_mass, np.array(P0.body_com)
    mh = 0.97e-3
    b = v0.p["body"]
    pos = [np.array([b["shaft_forward_offset"], s * b["shaft_lateral_offset"], b["motor_height"]]) for s in (1, -1)]
    m1 = m0 + 2 * mh
    c1 = (m0 * c0 + mh * (pos[0] + pos[1])) / m1
    assert P1.body_mass == pytest.approx(m1, rel=1e-12)
    assert P1.body_com == pytest.approx(list(c1), abs=1e-15)
    assert P1.body_com[2] < P0.body_com[2]                 # the motors hang below the CoM

    def shift(m, r):  # parallel-axis term of a point mass m at r from the new CoM
        return m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    I0 = np.array(P0.body_inertia)
    I0m = np.array([[I0[0], I0[3], I0[4]], [I0[3], I0[1], I0[5]], [I0[4], I0[5], I0[2]]])
    I1m = I0m + shift(m0, c0 - c1) + shift(mh, pos[0] - c1) + shift(mh, pos[1] - c1)
    I1 = np.array(P1.body_inertia)
    assert I1 == pytest.approx([I1m[0, 0], I1m[1, 1], I1m[2, 2], I1m[0, 1], I1m[0, 2], I1m[1, 2]], rel=1e-9, abs=1e-18)
    # the thermal side is unchanged by the mass: C23 doubles, R_fin in parallel (sec. 3.6.4)
    assert (P1.heatsink, P1.C23_heatsink, P1.C23) == (1, P0.C23_heatsink, P0.C23)


def test_heatsink_keys_validated():
    v = fs.Vehicle.load("thesis_3g2")
    v.p["thermal"]["heatsink_mass_each"] = -1e-3
    with pytest.raises(fs.VehicleFileError, match="thermal.heatsink_mass_each"):
        v.validate()
    v = fs.Vehicle.load("thesis_3g2")
    del v.p["body"]["motor_height"]
    with pytest.raises(fs.VehicleFileError, match="body.motor_height missing"):
        v.validate()
    v = fs.Vehicle.load("thesis_3g2")
    v.p["thermal"]["heatsink"] = 1
    with pytest.raises(fs.VehicleFileError, match="thermal.heatsink: expected true or false"):
        v.validate()


def test_scenario_heatsink_puts_the_mass_on_the_flying_vehicle():
    from fwmav_swarm.pollination.scenario import load_scenario
    on = load_scenario("hover", overrides={"swarm.heatsink": True}).load_vehicle()
    off = load_scenario("hover", overrides={"swarm.heatsink": False}).load_vehicle()
    assert on.flight_mass() - off.flight_mass() == pytest.approx(1.94e-3, rel=1e-12)
