"""The gap said in words (diagnose/localize.py): where the baseline disagrees with the data, and
silence where it does not."""
import numpy as np
import pytest

from fwmav_swarm.diagnose import synth
from fwmav_swarm.diagnose import localize
from fwmav_swarm.diagnose.simulate import Design, simulate_cached
from fwmav_swarm.vehicle import Vehicle


def _describe(data):
    v = Vehicle.load("baseline")
    des = Design.from_data(data, v)
    base = {c: x[0] for c, x in simulate_cached(des, [v], data.channels).items()}
    words, numbers = localize.describe(data.time, {c: data.columns[c] for c in data.channels}, base, des.drive,
                                       data.kind)
    return words, numbers


def test_lift_dip_at_stroke_reversal_in_words():
    data, _ = synth.synthesize("bench", {"stroke_plane_compliance": None}, 0.02, 7)
    words, _ = _describe(data)
    lift = [w for w in words if w.startswith("lift (force_z)")]
    assert lift, words
    assert "a negative dip the model misses) just after stroke reversal" in lift[0]
    assert "measured above the model mid-stroke" in lift[0]
    assert "grows with drive amplitude" in lift[0]
    # the wing's motion and the motor are unchanged: nothing said about them
    assert not [w for w in words if w.split(" (")[0] in ("current", "flap angle", "wing pitch", "motor voltage")], words


def test_worn_gearbox_lifts_less_than_the_model():
    data, _ = synth.synthesize("bench", {"gearbox_wear": None}, 0.02, 7)
    words, _ = _describe(data)
    lift = [w for w in words if w.startswith("lift (force_z)")]
    assert lift and "mean too high in the model" in lift[0], words


@pytest.mark.parametrize("kind", ["bench", "proof_mass"])
def test_nothing_said_without_a_gap(kind):
    clean, truth = synth.clean_record(kind, {})
    for seed in range(20):
        data, _ = synth.with_noise(clean, truth, 0.02, seed)
        words, _ = _describe(data)
        assert words == ["no channel differs from the baseline model beyond the measurement noise"], (seed, words)


def test_gap_below_the_noise_found_from_window_means():
    # bushing heat: 0.15 of the per-sample noise in the case temperature, but the same sign for minutes
    data, _ = synth.synthesize("thermal", {"bushing_friction_heat": None}, 0.02, 11)
    words, numbers = _describe(data)
    assert len(words) == 1 and words[0].startswith("case temperature (T_case_left): below the per-sample noise"), words
    assert "measured above the model" in words[0] and "last third" in words[0]
    assert numbers["T_case_left"]["systematic_p"] < 1e-6
    clean, truth = synth.clean_record("thermal", {})
    data, _ = synth.with_noise(clean, truth, 0.02, 11)
    words, numbers = _describe(data)
    assert words == ["no channel differs from the baseline model beyond the measurement noise"], words


def test_systematic_gap_statistic_is_calibrated_on_white_noise():
    rng = np.random.default_rng(0)
    p = [localize.systematic_gap(rng.standard_normal(2000), 1.0)[0] for _ in range(400)]
    assert 0.005 <= np.mean(np.array(p) < 0.05) <= 0.1   # about 5 % below 0.05
    assert localize.systematic_gap(rng.standard_normal(2000) + 0.2, 1.0)[0] < 1e-4   # a steady 0.2 sigma
