"""The thesis's measurements as summary figures (issue 13, item 1): the shipped set loads, every figure
names its source and provenance, bad files are refused with the file, figure and key named."""
import math

import pytest
import yaml

from fwmav_swarm.diagnose.figures import (PROVENANCES, Figure, FiguresFileError, load_figures,
                                          resolve_figures_path)


@pytest.fixture(scope="module")
def thesis():
    return load_figures("thesis")


def test_shipped_set_loads_by_name(thesis):
    assert thesis.name == "thesis"
    assert thesis.path.name == "figures.yaml" and thesis.path.parent.name == "thesis"
    assert len(thesis) >= 40
    assert all(isinstance(f, Figure) for f in thesis)
    # found by name, by directory and by file alike
    assert load_figures(thesis.path.parent).names() == thesis.names()
    assert load_figures(thesis.path).names() == thesis.names()


def test_every_figure_names_source_provenance_and_unit(thesis):
    for f in thesis:
        assert f.source.strip(), f.name
        assert f.unit.strip(), f.name
        assert f.provenance in PROVENANCES, f.name
        assert math.isfinite(f.value) and f.uncertainty > 0, f.name
        if f.uncertainty_source == "estimated":
            assert f.uncertainty_reason, f.name
        assert isinstance(f.conditions, dict), f.name
    counts = {p: len(thesis.by_provenance(p)) for p in PROVENANCES}
    assert all(n > 0 for n in counts.values()), counts
    assert not any(f.scorable for f in thesis.by_provenance("model-derived"))


def test_spot_values_equal_the_thesis(thesis):
    # sec. 3.6.4 / 3.6.5
    assert thesis["hover_case_80c_time"].value == 41.0 and thesis["hover_case_80c_time"].unit == "s"
    assert thesis["hover_cool_within_2c_time"].value == 352.0
    assert thesis["hover_heatsink_case_80c_time"].value == 83.0
    assert thesis["hover_current"].value == 0.24 and thesis["hover_current"].unit == "A"
    assert thesis["hover_effective_speed"].value == 841.0
    # Table 3.2, 3.3, sec. 3.2.1
    assert thesis["t32_resonant_amplitude_pkpk"].value == 154.7
    assert thesis["t32_resonant_irms"].value == 0.222 and thesis["t32_resonant_irms"].uncertainty == 0.006
    assert thesis["t33_gm15_gearmotor_effective_speed"].value == 351.0
    assert thesis["motor_unloaded_current_6v"].value == 63.7 and thesis["motor_unloaded_current_6v"].uncertainty == 8.1
    # Table 4.6, Table 6.3, sec. 6.3
    assert thesis["t46_rigid_lift_raw"].value == 49.0 and thesis["t46_rigid_lift_processed"].value == 72.5
    assert thesis["open_loop_flight_time"].value == 2.78 and thesis["open_loop_flight_time"].uncertainty == 0.48
    assert thesis["tether_mass"].value == 0.35 and thesis["marker_mass_each"].conditions["count"] == 5
    assert thesis["damping_forward_x"].printed_unit == "nM/m/s"


def test_gm15_amplitude_misprint_recorded(thesis):
    f = thesis["t32_gm15_amplitude_pkpk"]
    assert f.printed_value == 100.0 and f.printed_uncertainty == 7.6
    # the value used is what Table 3.3's effective speed means at 20 Hz: mean |theta_dot| = 2 pk-pk f
    rpm = thesis["t33_gm15_gearmotor_effective_speed"].value
    assert f.value == pytest.approx(rpm * 6.0 / (2 * 20.0), rel=1e-3)
    # and the resonant column's amplitude and speed obey the same definition as printed
    assert thesis["t33_resonant_effective_speed"].value == pytest.approx(
        2 * thesis["t32_resonant_amplitude_pkpk"].value * 20.0 / 6.0, rel=1e-3)


def _write(tmp_path, figures, **top):
    doc = {"format_version": 1, "name": "bad", "figures": figures, **top}
    p = tmp_path / "figures.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


GOOD = {"name": "hover_current", "value": 0.24, "unit": "A", "uncertainty": 0.02, "uncertainty_source": "estimated",
        "uncertainty_reason": "two digits", "source": "sec. 3.6.4", "provenance": "bench-measured",
        "conditions": {"current_rms_a": 0.24}}


def test_good_minimal_file_loads(tmp_path):
    s = load_figures(_write(tmp_path, [GOOD]))
    assert s["hover_current"].value == 0.24


@pytest.mark.parametrize("key", ["value", "unit", "source", "provenance", "uncertainty", "conditions"])
def test_missing_key_names_file_figure_and_key(tmp_path, key):
    bad = {k: v for k, v in GOOD.items() if k != key}
    p = _write(tmp_path, [bad])
    with pytest.raises(FiguresFileError) as e:
        load_figures(p)
    msg = str(e.value)
    assert str(p) in msg and "'hover_current'" in msg and f"'{key}'" in msg and "missing" in msg


def test_nan_value_is_refused(tmp_path):
    p = tmp_path / "figures.yaml"
    text = yaml.safe_dump({"format_version": 1, "figures": [dict(GOOD, value=0.0)]}).replace("value: 0.0", "value: .nan")
    p.write_text(text)
    with pytest.raises(FiguresFileError) as e:
        load_figures(p)
    msg = str(e.value)
    assert str(p) in msg and "'hover_current'" in msg and "'value'" in msg and "finite" in msg


@pytest.mark.parametrize("change, key, words", [
    ({"provenance": "flight-guessed"}, "provenance", "expected one of"),
    ({"uncertainty": 0.0}, "uncertainty", "> 0"),
    ({"uncertainty": -1.0}, "uncertainty", "> 0"),
    ({"value": "abc"}, "value", "expected a number"),
    ({"unit": ""}, "unit", "non-empty"),
    ({"source": "  "}, "source", "non-empty"),
    ({"uncertainty_source": "guessed"}, "uncertainty_source", "expected one of"),
    ({"name": "Hover Current"}, "name", "snake_case"),
    ({"colour": "red"}, "colour", "unknown key"),
])
def test_bad_values_name_file_figure_and_key(tmp_path, change, key, words):
    p = _write(tmp_path, [dict(GOOD, **change)])
    with pytest.raises(FiguresFileError) as e:
        load_figures(p)
    msg = str(e.value)
    assert str(p) in msg and f"'{key}'" in msg and words in msg


def test_estimated_uncertainty_needs_a_reason(tmp_path):
    bad = {k: v for k, v in GOOD.items() if k != "uncertainty_reason"}
    with pytest.raises(FiguresFileError, match="'hover_current', key 'uncertainty_reason'"):
        load_figures(_write(tmp_path, [bad]))


def test_duplicate_names_and_unknown_set(tmp_path):
    with pytest.raises(FiguresFileError, match="duplicate"):
        load_figures(_write(tmp_path, [GOOD, GOOD]))
    with pytest.raises(FiguresFileError, match="shipped sets: .*thesis"):
        resolve_figures_path("no_such_set")
