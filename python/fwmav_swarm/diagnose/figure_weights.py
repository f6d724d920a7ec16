"""How much a fit should trust each summary figure (0 = never score it, 1 = strongest): the judgements
of docs/real-vehicle-evidence.md ("The figures and their weights"), one rule per group, not fitted.
The figure diagnosis (figure_diagnosis.py) divides each figure's uncertainty by sqrt(weight)."""
from __future__ import annotations

# (prefix or exact name, weight, reason); first match wins
RULES = [
    ("t32_gm15_amplitude_pkpk", 0.5, "misprint resolved from Table 3.3 (value inferred, not printed)"),
    ("t32_resonant_", 0.9, "printed spread over 76 cycles, clear conditions; proof-mass inertia not printed"),
    ("t32_gm15_", 0.7, "printed spread; the gearmotor's 'load position was not consistent' (sec. 3.4)"),
    ("t33_gm15_gearmotor_effective_speed", 0.8, "same test as Table 3.2; carries the misprint resolution"),
    ("t33_resonant_effective_speed", 0.8, "same test as Table 3.2, consistent with its amplitude"),
    ("t33_", 0.3, "derived in the thesis from torque, speed and weight: redundant"),
    ("resonant_efficiency_40pct", 0.3, "initial experiment set, read from a sweep figure"),
    ("resonant_max_mech", 0.3, "initial experiment set, 'just over 1 W'"),
    ("gm15_max_mech", 0.3, "initial experiment set"),
    ("motor_unloaded_current_6v", 0.8, "50 motors, printed spread; the flight motors are the < 55 mA tail"),
    ("gearbox_added_current_3v", 0.7, "printed spread, skewed distribution"),
    ("motor_no_load_speed", 0.5, "range only; text and Table 3.1 disagree on the rating"),
    ("hover_current", 0.5, "measured, but how this 'hover' point was obtained from flight is not shown"),
    ("hover_effective_speed", 0.3, "conflicts with every lift figure for a wing (see Conflicts)"),
    ("hover_case_80c_time", 0.7, "direct measurement; inherits the hover point's conditions"),
    ("hover_heatsink_case_80c_time", 0.7, "direct measurement; inherits the hover point's conditions"),
    ("hover_cool", 0.5, "the thesis's own tuned thermal model does not reproduce it (see Conflicts)"),
    ("hover_heatsink_cool", 0.5, "the thesis's own tuned thermal model does not reproduce it (see Conflicts)"),
    ("rigid_wing_resonance_frequency", 0.6, "1 Hz sweep steps; wear and spring asymmetry shift it"),
    ("t46_rigid_lift_raw", 0.8, "raw load-cell mean: a periodic inertial force has zero mean; drive not stated"),
    ("t46_rigid_lift_processed", 0.4, "the processing changed the mean, which removing periodic inertia cannot do"),
    ("t46_rigid_power", 0.5, "input less inertial power: holds motor and gearbox losses"),
    ("t46_twist_", 0.4, "flexible wings (not the baseline's rigid wing); amplitude not printed"),
    ("t44_", 0.3, "fit slope of an earlier system (no shaft bearing)"),
    ("total_mass", 0.6, "weighed, but what it includes is not stated; conflicts with the tether's 6 %"),
    ("tether_weight_fraction", 0.5, "one printed per cent; implies 5.83 g, not 3.2 + 1.1 g"),
    ("damper_mass_each", 0.9, "weighed"),
    ("marker_mass_each", 0.9, "weighed"),
    ("tether_mass", 0.8, "weighed; the share hanging on the vehicle varies with height"),
    ("heatsink_mass_each", 0.9, "weighed"),
    ("rigid_wing_assembly_mass", 0.9, "weighed"),
    ("resonant_actuator_mass", 0.9, "weighed"),
    ("peak_lift_to_weight", 0.6, "drive and wing of the peak not printed"),
    ("pitch_oscillation_no_dampers", 0.3, "'on the order of'; stroke and mass not printed"),
    ("open_loop_flight_time", 0.4, "printed spread; ends by tether, wear and calibration, not only physics"),
    ("roll_", 0.3, "controller-, tether- and wear-limited"),
    ("full_pid_", 0.3, "controller-, tether- and wear-limited"),
    ("open_loop_roll_mse", 0.2, "unit not printed"),
    ("open_loop_pitch_mse", 0.2, "unit not printed"),
    ("damping_forward_x", 0.4, "unit misprinted; pendulum conditions not printed; Y > X unexplained"),
    ("damping_lateral_y", 0.4, "unit misprinted; pendulum conditions not printed; Y > X unexplained"),
    ("damping_vertical_z", 0.4, "unit misprinted; pendulum conditions not printed"),
]


def weight(f) -> tuple[float, str]:
    if f.provenance == "model-derived":
        return 0.0, "the thesis's model output or a normalisation: comparison only"
    for key, w, why in RULES:
        if f.name == key or (key.endswith("_") and f.name.startswith(key)) or f.name.startswith(key):
            return w, why
    raise KeyError(f"no weight rule for {f.name}")
