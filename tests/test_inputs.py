"""Bad input is rejected with a clear error; a diverging vehicle is flagged, not propagated."""
import math

import numpy as np
import pytest

import fwmav_swarm as fs


@pytest.fixture(scope="module")
def swarm():
    return fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=3, mode="bench")


def test_drive_shape_checked(swarm):
    with pytest.raises(ValueError, match=r"vpp \[V\]: expected shape \(3, 2\)"):
        swarm.set_drive(vpp=np.ones((4, 2)))


def test_drive_nan_rejected(swarm):
    with pytest.raises(ValueError, match=r"vb \[V\]: contains NaN"):
        swarm.set_drive(vb=[[2.5, np.nan]] * 3)


def test_drive_range_checked(swarm):
    with pytest.raises(ValueError, match=r"vb \[V\]: values must lie in \[0.0, 5.0\]"):
        swarm.set_drive(vb=6.0)
    with pytest.raises(ValueError, match="freq"):
        swarm.set_drive(freq=-1.0)


def test_non_numeric_rejected(swarm):
    with pytest.raises(ValueError, match="wind"):
        swarm.set_wind("strong")


def test_step_count_checked(swarm):
    with pytest.raises(ValueError, match="non-negative integer"):
        swarm.step(-1)
    with pytest.raises(ValueError, match="non-negative integer"):
        swarm.step(1.5)


def test_constructor_arguments_checked():
    v = fs.Vehicle.load("thesis_3g2")
    with pytest.raises(ValueError, match="n: expected a positive integer"):
        fs.Swarm(v, n=0)
    with pytest.raises(ValueError, match="dt"):
        fs.Swarm(v, n=1, dt=0.5)
    with pytest.raises(ValueError, match="mode must be one of"):
        fs.Swarm(v, n=1, mode="hover")
    with pytest.raises(ValueError, match="threads"):
        fs.Swarm(v, n=1, threads=-2)


def test_reset_positions_checked(swarm):
    with pytest.raises(ValueError, match=r"positions \[m\]"):
        swarm.reset(positions=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="indices"):
        swarm.reset(indices=[5])


def test_engine_rejects_inconsistent_params():
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=1)
    p = s.params(0)
    p.strip_r = p.strip_r[:-1]
    with pytest.raises(ValueError, match="strip_r, strip_chord and strip_dr"):
        s.set_params(0, p)


def test_views_are_zero_copy(swarm):
    a = swarm.theta
    swarm.theta[1, 0] = 0.123
    assert a[1, 0] == 0.123
    assert not a.flags.owndata
    swarm.reset()


def test_diverging_vehicle_is_flagged_and_frozen():
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=2, mode="bench")
    p = s.params(0)
    p.k_stop = 1e4  # absurdly stiff stopper: explicit RK4 blows up at the default dt
    s.set_params(0, p)
    s.set_drive(vpp=2.4, vb=2.5, freq=22.0)
    s.step(500)
    assert s.events_of(0) and "diverged" in s.events_of(0)
    assert s.active[0] == 0 and s.active[1] == 1
    assert np.all(np.isfinite(s.theta)) and np.all(np.isfinite(s.phi_dot))
    t_frozen = s.time[0]
    s.step(10)
    assert s.time[0] == t_frozen and s.time[1] > t_frozen


# ---------------------------------------------------------------- vehicle files
def write(tmp_path, text, name="v.yaml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_vehicle_unknown_key_named(tmp_path):
    f = write(tmp_path, "wing:\n  lenght: {value: 70, unit: mm, source: typo}\n")
    with pytest.raises(fs.VehicleFileError, match=r"v.yaml: unknown parameter wing.lenght"):
        fs.Vehicle.load(f)


def test_vehicle_unknown_section_named(tmp_path):
    f = write(tmp_path, "wings:\n  length: {value: 70, unit: mm}\n")
    with pytest.raises(fs.VehicleFileError, match=r"unknown section 'wings'"):
        fs.Vehicle.load(f)


def test_vehicle_bad_unit_named(tmp_path):
    f = write(tmp_path, "wing:\n  length: {value: 70, unit: furlong}\n")
    with pytest.raises(ValueError, match=r"wing.length: unknown unit 'furlong'"):
        fs.Vehicle.load(f)


def test_vehicle_bad_value_named(tmp_path):
    f = write(tmp_path, "wing:\n  length: {value: long, unit: mm}\n")
    with pytest.raises(fs.VehicleFileError, match=r"wing.length: value must be a number"):
        fs.Vehicle.load(f)
    f = write(tmp_path, "wing:\n  length: {value: -70, unit: mm}\n")
    with pytest.raises(fs.VehicleFileError, match=r"wing.length must be positive"):
        fs.Vehicle.load(f)
    f = write(tmp_path, "wing:\n  length: 70\n")
    with pytest.raises(fs.VehicleFileError, match=r"expected \{value: ..., unit: ..., source: ...\}"):
        fs.Vehicle.load(f)


def test_vehicle_bad_effect_named(tmp_path):
    f = write(tmp_path, "effects:\n  gearbox_wear: {enabled: true, params: [2.0]}\n")
    with pytest.raises(fs.VehicleFileError, match=r"effects.gearbox_wear: .*outside its range"):
        fs.Vehicle.load(f)
    f = write(tmp_path, "effects:\n  flux_capacitor: {enabled: true}\n")
    with pytest.raises(fs.VehicleFileError, match=r"unknown effect 'flux_capacitor'"):
        fs.Vehicle.load(f)


def test_vehicle_missing_file():
    with pytest.raises(fs.VehicleFileError, match="not found.*thesis_3g2"):
        fs.Vehicle.load("no_such_vehicle")


def test_vehicle_override_file_inherits_defaults(tmp_path):
    f = write(tmp_path, "name: heavy\nbody:\n  total_mass: {value: 3.5, unit: g, source: test}\n"
                        "effects:\n  gearbox_wear: {enabled: true}\n")
    v = fs.Vehicle.load(f)
    assert v.p["body"]["total_mass"] == pytest.approx(3.5e-3)
    assert v.p["wing"]["length"] == pytest.approx(0.07)
    assert v.effect_on("gearbox_wear") and v.effect_on("winding_temp_coeff")
