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
