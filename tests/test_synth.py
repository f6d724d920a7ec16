"""fwmav-swarm synth: data in the measured-data format, noise as a fraction of channel RMS, truth.json."""
import json

import numpy as np
import pytest

from fwmav_swarm.diagnose import measured, synth


def test_writes_readable_data_and_truth(tmp_path):
    data, truth = synth.synthesize("bench", synth.parse_hidden(["gearbox_wear=0.2"]), 0.0, 1)
    synth.write_synthetic(data, truth, tmp_path)
    d = measured.read(tmp_path)
    assert d.kind == "bench" and d.vehicle == "baseline"
    assert set(synth.CHANNELS["bench"]) == set(d.channels)
    t = json.loads((tmp_path / "truth.json").read_text())
    assert t["hidden"] == [{"effect": "gearbox_wear", "params": {"wear": 0.2}}]
    assert t["vehicle_path"].endswith("baseline.yaml")
    # the drive sweep covers several amplitudes and two frequencies
    assert len(np.unique(d.columns["drive_vpp_left"])) == 3 and set(np.unique(d.columns["drive_freq_left"])) == {20.0, 23.0}


def test_noise_is_a_fraction_of_channel_rms_and_seeded():
    clean, _ = synth.synthesize("proof_mass", {}, 0.0, 0)
    a, _ = synth.synthesize("proof_mass", {}, 0.05, 7)
    b, _ = synth.synthesize("proof_mass", {}, 0.05, 7)
    for c in clean.channels:
        rms = np.sqrt(np.mean(clean.columns[c] ** 2))
        n = a.columns[c] - clean.columns[c]
        assert np.std(n) == pytest.approx(0.05 * rms, rel=0.1)
        np.testing.assert_array_equal(a.columns[c], b.columns[c])


def test_hidden_effect_changes_the_data():
    base, _ = synth.synthesize("bench", {}, 0.0, 0)
    dip, _ = synth.synthesize("bench", {"stroke_plane_compliance": None}, 0.0, 0)
    assert np.sqrt(np.mean((dip.columns["force_z"] - base.columns["force_z"]) ** 2)) > 0.1 * np.std(base.columns["force_z"])


@pytest.mark.parametrize("spec,match", [("twist_lift_factor=abc", "VALUE must be a number"),
                                        ("wake_capture=0.9", r"gain must lie in \[0, 0.5\]"),
                                        ("nope", "unknown effect"),
                                        ("wake_capture=0.2,0.9", r"decay must lie in \[0.01, 0.5\]"),
                                        ("gearbox_wear=0.1,0.2", r"gearbox_wear has 1 parameter\(s\) \(wear\), got 2"),
                                        ("twist_lift_factor=1.3,x", "VALUE must be a number")])
def test_parse_hidden_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        synth.parse_hidden([spec])


def test_hidden_first_parameters_in_order():
    h = synth.parse_hidden(["twist_lift_factor=1.353,2.0", "gearbox_wear=0.2", "stopper_rebound"])
    assert h == {"twist_lift_factor": (1.353, 2.0), "gearbox_wear": 0.2, "stopper_rebound": None}
    _, truth = synth.synthesize("bench", {"twist_lift_factor": (1.353, 2.0)}, 0.0, 0)
    assert truth["hidden"][0]["params"] == {"lift_factor": 1.353, "drag_factor": 2.0}


# ------------------------------------------------------------------ sensor nuisances (issue 16)
def test_sensor_delay_gain_offset_drift_exact():
    """--delay d: every measured channel is the true state d seconds earlier (an exact shift by
    d / sample interval samples, the first ones at rest); gain, offset and drift as given."""
    clean, _ = synth.synthesize("bench", {}, 0.0, 0)
    s = synth.parse_sensor("bench", delay=0.004, offset=["force_z=0.01"], gain=["current_left=1.05"],
                           drift=["torque_x=0.0002"])
    d, truth = synth.synthesize("bench", {}, 0.0, 0, sensor=s)
    t = d.time
    np.testing.assert_allclose(d.columns["theta_left"][2:], clean.columns["theta_left"][:-2], rtol=0, atol=1e-15)
    assert np.all(d.columns["theta_left"][:2] == clean.columns["theta_left"][0])
    np.testing.assert_allclose(d.columns["force_z"][2:], clean.columns["force_z"][:-2] + 0.01, atol=1e-15)
    np.testing.assert_allclose(d.columns["current_left"][2:], 1.05 * clean.columns["current_left"][:-2], atol=1e-15)
    np.testing.assert_allclose(d.columns["torque_x"][2:], clean.columns["torque_x"][:-2] + 0.0002 * t[2:], atol=1e-15)
    assert truth["sensor"] == {"delay_s": 0.004, "offset": {"force_z": 0.01}, "gain": {"current_left": 1.05},
                               "drift": {"torque_x": 0.0002}, "noise_corr": 0.0}
    # the drive (the command) is not delayed
    np.testing.assert_array_equal(d.columns["drive_vpp_left"], clean.columns["drive_vpp_left"])


def test_coloured_noise_is_ar1_of_the_same_rms():
    clean, _ = synth.synthesize("proof_mass", {}, 0.0, 0)
    a, _ = synth.synthesize("proof_mass", {}, 0.05, 7, sensor=synth.parse_sensor("proof_mass", noise_corr=0.7))
    for c in clean.channels:
        e = a.columns[c] - clean.columns[c]
        rms = np.sqrt(np.mean(clean.columns[c] ** 2))
        assert np.std(e) == pytest.approx(0.05 * rms, rel=0.15)
        r1 = np.corrcoef(e[1:], e[:-1])[0, 1]
        assert r1 == pytest.approx(0.7, abs=0.06), c
    # white noise with the sensor given but no colour: lag-1 correlation near 0
    w, _ = synth.synthesize("proof_mass", {}, 0.05, 7, sensor=synth.parse_sensor("proof_mass"))
    e = w.columns["theta_left"] - clean.columns["theta_left"]
    assert abs(np.corrcoef(e[1:], e[:-1])[0, 1]) < 0.06


@pytest.mark.parametrize("kw,match", [
    ({"delay": -0.001}, "--delay: expected the delay"),
    ({"delay": float("nan")}, "--delay"),
    ({"delay": 5.0}, "--delay"),
    ({"noise_corr": 1.0}, r"--noise-corr: expected .* \[0, 1\)"),
    ({"offset": ["force_q=1"]}, "--offset 'force_q=1': expected CH=VALUE with CH one of the bench"),
    ({"offset": ["force_z"]}, "--offset 'force_z': expected CH=VALUE"),
    ({"gain": ["force_z=0"]}, r"--gain 'force_z=0': VALUE must be a positive number"),
    ({"drift": ["force_z=x"]}, r"--drift 'force_z=x': VALUE must be a finite number \[N/s\]"),
    ({"gain": ["force_z=1.1", "force_z=1.2"]}, "channel force_z given twice"),
])
def test_parse_sensor_errors(kw, match):
    with pytest.raises(ValueError, match=match):
        synth.parse_sensor("bench", **kw)


def test_synth_cli_sensor_flags(tmp_path):
    from fwmav_swarm.cli import main
    assert main(["synth", "--experiment", "proof_mass", "--delay", "0.002", "--gain", "theta_left=1.1",
                 "--noise-corr", "0.5", "--noise", "0.01", "-o", str(tmp_path)]) == 0
    t = json.loads((tmp_path / "truth.json").read_text())
    assert t["sensor"]["delay_s"] == 0.002 and t["sensor"]["gain"] == {"theta_left": 1.1}
    assert main(["synth", "--experiment", "proof_mass", "--offset", "force_z=1", "-o", str(tmp_path)]) == 2
