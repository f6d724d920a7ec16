# The thesis's measurements as summary figures (issue 13, item 1).
# Thesis: "Design and Control of a Resonant, Flapping Wing Micro Aerial Vehicle Capable of Controlled
# Flight" (../shared/seed/000_b484b17cca04309e.txt). Every value below was read in the thesis text at
# the section / table named in `source`; the text carries no page numbers, so sections, tables and
# figures are cited. Format: docs/measured-data.md, "Summary figures". Loader and validator:
# fwmav_swarm.diagnose.figures.load_figures("thesis").
#
# provenance:
#   flight-measured  measured on the free-flying (tethered) vehicle, ch. 5-6
#   bench-measured   measured on a bench: load cell, proof mass, dynamometer, thermometer, scale, pendulum
#   model-derived    output of the thesis's own model (or a normalisation / ratio involving it): for
#                    comparison only, never to score the simulator
# uncertainty_source: printed (the thesis prints the +-) or estimated (uncertainty_reason says why).
# Units: SI or a clearly named unit (rpm = mean |d theta/dt| of the output shaft in revolutions per
# minute, deg, degC, mN, N*mm, mA, %); conditions carry their unit in the key name.
format_version: 1
name: thesis
description: Summary figures printed in the thesis that the simulator can reproduce, with their conditions.
source: "L. Hines (thesis), ../shared/seed/000_b484b17cca04309e.txt"

figures:
  # ------------------------------------------------------------------ ch. 3: actuator, Table 3.2 / 3.3
  - name: t32_gm15_torque
    value: 4.04
    unit: N*mm
    uncertainty: 2.00
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), GM15 column"
    provenance: bench-measured
    conditions: &t32_gm15
      mode: proof_mass
      actuator: GM15 gearmotor alone (no spring)
      frequency_hz: 20.0
      motor_vrms_v: 4.53
      proof_mass_inertia_kg_m2: 5.57e-7
      steady_state_cycles: 76
    notes: >-
      Peak torque = load inertia x peak angular acceleration of the proof mass, by inverse dynamics of the
      filmed load angle (eq. 3.2). "Maximal performance for 20 Hz actuation". The proof-mass inertia is
      not printed ("similar to the FWMAV wings in [56]"); 5.57e-7 kg m^2 is what both Table 3.2 columns give
      as torque / (amplitude (2 pi 20 Hz)^2) with the GM15 amplitude read as 52.6 deg (see t32_gm15_amplitude_pkpk).

  - name: t32_gm15_efficiency
    value: 4.29
    unit: "%"
    uncertainty: 0.45
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), GM15 column"
    provenance: bench-measured
    conditions: *t32_gm15
    notes: "Mechanical power of the proof mass (inverse dynamics) over electrical power V_rms I_rms (eq. 3.1)."

  - name: t32_gm15_amplitude_pkpk
    value: 52.65
    unit: deg
    uncertainty: 4.0
    uncertainty_source: estimated
    uncertainty_reason: >-
      the printed +-7.6 deg belongs to the printed 100 deg; the same relative spread (7.6 %) is applied to
      the value used here
    printed_value: 100.0
    printed_uncertainty: 7.6
    source: "Table 3.2 (sec. 3.4), GM15 column, printed 100.0 +- 7.6 deg; value from Table 3.3 (GM15 gearmotor effective speed 351 rpm)"
    provenance: bench-measured
    conditions: *t32_gm15
    notes: >-
      MISPRINT RESOLVED. Table 3.2 prints 100.0 +- 7.6 deg; this data set uses 52.65 deg = 351 rpm x 6 / (2 x 20 Hz),
      the amplitude that Table 3.3's effective speed of the same test means (effective speed = mean |theta_dot|,
      2 x pk-pk x f; the resonant column checks: 154.7 deg at 20 Hz = 1031 rpm, as printed). Every other number
      the thesis derives from this column agrees with 52.6 deg and not with 100 deg: (1) torque is inertia x peak
      acceleration, so torque ratio = amplitude ratio: 11.87 / 4.04 = 2.938 = 154.7 / 52.65 (100 deg gives 1.547);
      (2) efficiency ~ amplitude^2 / (V I): 48.14 % x (52.65 / 154.7)^2 x (4.70 x 0.222) / (4.53 x 0.299) = 4.29 %
      as printed (100 deg gives 15.5 %); (3) the text's "speed is also increased by 193.7 %" is 1031 / 351 - 1
      (100 deg would be 667 rpm, +54.6 %); (4) power density 127 W/kg = 4.04 N mm x 351 rpm / 1.169 g.
      See docs/real-vehicle-evidence.md, "Table 3.2 misprint".

  - name: t32_gm15_vrms
    value: 4.53
    unit: V
    uncertainty: 0.06
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), GM15 column"
    provenance: bench-measured
    conditions: *t32_gm15
    notes: "RMS voltage across the motor (DAQ, sec. 3.4). Above 4.5 V the load amplitude no longer grew (sec. 3.4)."

  - name: t32_gm15_irms
    value: 0.299
    unit: A
    uncertainty: 0.016
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), GM15 column"
    provenance: bench-measured
    conditions: *t32_gm15

  - name: t32_resonant_torque
    value: 11.87
    unit: N*mm
    uncertainty: 0.57
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), resonant actuator column"
    provenance: bench-measured
    conditions: &t32_res
      mode: proof_mass
      actuator: GM15 gearmotor with the 18 N mm/rad parallel spring
      frequency_hz: 20.0
      motor_vrms_v: 4.70
      proof_mass_inertia_kg_m2: 5.57e-7
      steady_state_cycles: 76
    notes: "Peak torque = load inertia x peak angular acceleration (eq. 3.2)."

  - name: t32_resonant_efficiency
    value: 48.14
    unit: "%"
    uncertainty: 1.6
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), resonant actuator column"
    provenance: bench-measured
    conditions: *t32_res

  - name: t32_resonant_amplitude_pkpk
    value: 154.7
    unit: deg
    uncertainty: 4.7
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), resonant actuator column"
    provenance: bench-measured
    conditions: *t32_res

  - name: t32_resonant_vrms
    value: 4.70
    unit: V
    uncertainty: 0.08
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), resonant actuator column"
    provenance: bench-measured
    conditions: *t32_res

  - name: t32_resonant_irms
    value: 0.222
    unit: A
    uncertainty: 0.006
    uncertainty_source: printed
    source: "Table 3.2 (sec. 3.4), resonant actuator column"
    provenance: bench-measured
    conditions: *t32_res

  - name: t33_gm15_gearmotor_effective_speed
    value: 351.0
    unit: rpm
    uncertainty: 27.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; the 7.6 % relative spread of Table 3.2's amplitude of the same test"
    source: "Table 3.3 (sec. 3.4), GM15 Gearmotor column"
    provenance: bench-measured
    conditions: *t32_gm15
    notes: >-
      "Effective speed = average angular velocity" of the output (eq. 3.2), here mean |theta_dot| in rpm.
      The GM15 Motor column's 8775 rpm is this speed x 25 (the gear ratio), not a separate measurement; the
      Metal Gearmotor column (351 rpm) is a different gearbox, not simulated.

  - name: t33_resonant_effective_speed
    value: 1031.0
    unit: rpm
    uncertainty: 31.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; the 3.0 % relative spread of Table 3.2's amplitude of the same test (154.7 +- 4.7 deg)"
    source: "Table 3.3 (sec. 3.4), Resonant Actuator column"
    provenance: bench-measured
    conditions: *t32_res
    notes: "Equals 2 x 154.7 deg x 20 Hz in rpm: the definition used throughout (mean |theta_dot| x 30 / pi)."

  - name: t33_resonant_power_density
    value: 974.0
    unit: W/kg
    uncertainty: 57.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; torque (4.8 %) and speed (3.0 %) relative spreads added in quadrature"
    source: "Table 3.3 (sec. 3.4), Resonant Actuator column (weight 1.316 g)"
    provenance: bench-measured
    conditions: *t32_res
    notes: "Equals peak torque x effective speed / actuator weight: 11.87 N mm x 1031 rpm / 1.316 g = 974 W/kg."

  - name: t33_gm15_gearmotor_power_density
    value: 127.0
    unit: W/kg
    uncertainty: 64.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; the torque's printed relative spread (2.00 / 4.04 = 50 %)"
    source: "Table 3.3 (sec. 3.4), GM15 Gearmotor column (weight 1.169 g)"
    provenance: bench-measured
    conditions: *t32_gm15
    notes: "Equals 4.04 N mm x 351 rpm / 1.169 g = 127 W/kg (with 100 deg, i.e. 667 rpm, it would be 241 W/kg)."

  - name: resonant_efficiency_40pct_amplitude_pkpk
    value: 32.75
    unit: deg
    uncertainty: 5.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; read off an amplitude sweep with a few points (Fig. 3.18), of the initial experiment set"
    source: "sec. 3.4 (text after Fig. 3.19; ch. 3 conclusion: 'above 33 deg'), Fig. 3.18"
    provenance: bench-measured
    conditions:
      mode: proof_mass
      actuator: GM15 gearmotor with parallel spring
      frequency_hz: 17.0
      proof_mass_inertia_kg_m2: 5.57e-7
    notes: >-
      The resonant actuator exceeds 40 % efficiency above this peak-to-peak amplitude. The thesis warns that the
      Fig. 3.13-3.19 data are "from an initial set of experiments and not exactly representative of the final values".

  - name: resonant_max_mech_power_17hz
    value: 1.0
    unit: W
    uncertainty: 0.15
    uncertainty_source: estimated
    uncertainty_reason: "printed only as 'just over 1 W'; initial experiment set (sec. 3.4 caveat)"
    source: "sec. 3.4, Fig. 3.18 (amplitude sweep)"
    provenance: bench-measured
    conditions:
      mode: proof_mass
      actuator: GM15 gearmotor with parallel spring
      frequency_hz: 17.0
      proof_mass_inertia_kg_m2: 5.57e-7
    notes: "Highest mechanical power of the amplitude sweep (GM15 alone: 0.35 W, figure gm15_max_mech_power_17hz)."

  - name: gm15_max_mech_power_17hz
    value: 0.35
    unit: W
    uncertainty: 0.05
    uncertainty_source: estimated
    uncertainty_reason: "printed without a spread; initial experiment set (sec. 3.4 caveat)"
    source: "sec. 3.4, Fig. 3.17 / 3.18 text"
    provenance: bench-measured
    conditions:
      mode: proof_mass
      actuator: GM15 gearmotor alone (no spring)
      frequency_hz: 17.0
      proof_mass_inertia_kg_m2: 5.57e-7

  # ------------------------------------------------------------------ sec. 3.2.1: component characterisation
  - name: motor_unloaded_current_6v
    value: 63.7
    unit: mA
    uncertainty: 8.1
    uncertainty_source: printed
    source: "sec. 3.2.1, Fig. 3.6 (50 motors)"
    provenance: bench-measured
    conditions:
      mode: unloaded_dc
      actuator: GM15 motor without gearbox
      motor_dc_voltage_v: 6.0
      averaging_time_s: 1.0
      sample_motors: 50
    notes: >-
      Mean and spread of 50 motors. About 10 % of the motors drew less than 55 mA "and these are chosen for
      system fabrication": the vehicle's motors are from the low tail, not the mean.

  - name: gearbox_added_current_3v
    value: 6.0
    unit: mA
    uncertainty: 6.5
    uncertainty_source: printed
    source: "sec. 3.2.1, Fig. 3.7"
    provenance: bench-measured
    conditions:
      mode: unloaded_dc
      actuator: GM15 25:1 plastic gearhead on one motor (motor draw subtracted)
      motor_dc_voltage_v: 3.0
      averaging_time_s: 1.0
    notes: "63 % of the gearheads add less than 5 mA."

  - name: motor_no_load_speed
    value: 2450.0
    unit: rpm
    uncertainty: 350.0
    uncertainty_source: estimated
    uncertainty_reason: "the measured range 2100-2800 rpm (sec. 3.2.1) read as centre +- half-range; Table 3.1 prints 2450 +- 350"
    source: "sec. 3.2.1 (measured 2100-2800 rpm); Table 3.1 (2450 +- 350 rpm)"
    provenance: bench-measured
    conditions:
      mode: unloaded_dc
      actuator: GM15 motor (tachometer)
      motor_dc_voltage_v: 6.0
    notes: >-
      Motor shaft speed (not output shaft). Sec. 3.2.1 also calls the rated value 1550 rpm, against Table 3.1's
      2450 +- 350: the text contradicts the table; the measured range is what is recorded here. The tachometer
      tests "were also seen to have significant variability".

  # ------------------------------------------------------------------ sec. 3.6: thermal, hover operating point
  - name: hover_current
    value: 0.24
    unit: A
    uncertainty: 0.02
    uncertainty_source: estimated
    uncertainty_reason: >-
      not printed; two digits (+-0.005 A rounding) widened to include the motor-to-motor spread of the
      unloaded current (sec. 3.2.1) and the unstated way the point was obtained from flight
    source: "sec. 3.6.4 (text after Fig. 3.26), Fig. 3.26 caption, sec. 3.6.5"
    provenance: bench-measured
    conditions: &hover_point
      mode: thermal
      actuator: resonant actuator, reciprocal operation (wing or proof mass not stated)
      current_rms_a: 0.24
      effective_speed_rpm: 841.0
      frequency_hz: 23.0
      ambient_temperature_degc: 25.0
      heatsink: false
    notes: >-
      "the hover operating point, which corresponds to a current of 0.24 A and a speed of 841 rpm". It is the
      operating point of a bench thermal test that the thesis calls hover; the thesis does not show how it was
      obtained from flight. The frequency (Table 6.1's 23 Hz) and ambient (T0 = 25 degC of eq. 3.4) are not
      printed for this test and are assumptions. RMS current assumed (the thesis measures RMS current elsewhere).

  - name: hover_effective_speed
    value: 841.0
    unit: rpm
    uncertainty: 42.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 5 %, the tachometer 'was seen to have significant variability' (sec. 3.2.1)"
    source: "sec. 3.6 (Archimedes number paragraph), sec. 3.6.4, Fig. 3.26 caption"
    provenance: bench-measured
    conditions: *hover_point
    notes: >-
      Effective speed = mean |theta_dot| of the output; at 23 Hz 841 rpm means 841 x 6 / (2 x 23) = 109.7 deg
      peak to peak (126 deg at 20 Hz).

  - name: hover_case_80c_time
    value: 41.0
    unit: s
    uncertainty: 4.0
    uncertainty_source: estimated
    uncertainty_reason: >-
      not printed; one run with a non-contact thermometer, and 'limitations of the dynamometer made it
      difficult to conduct precise replicate trials' (sec. 3.6.4): 10 %
    source: "sec. 3.6.4 (text after Fig. 3.26), Fig. 3.26"
    provenance: bench-measured
    conditions: *hover_point
    notes: "Time for the case to reach the critical 80 degC from room temperature at the hover point, no heatsink."

  - name: hover_cool_within_2c_time
    value: 352.0
    unit: s
    uncertainty: 35.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; one run (see hover_case_80c_time): 10 %"
    source: "sec. 3.6.4 (text after Fig. 3.26), Fig. 3.26"
    provenance: bench-measured
    conditions:
      <<: *hover_point
      drive_after_80c: off
    notes: "Time to return within 2 degC of room temperature after the drive stops at 80 degC (actuator not spinning)."

  - name: hover_heatsink_case_80c_time
    value: 83.0
    unit: s
    uncertainty: 8.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; one run: 10 %"
    source: "sec. 3.6.5 (last paragraph), Fig. 3.26"
    provenance: bench-measured
    conditions:
      <<: *hover_point
      heatsink: true
      heatsink_mass_g: 0.97
    notes: "With the 0.97 g copper heatsink; '+102.4 % operating time' is 83 / 41 - 1."

  - name: hover_heatsink_cool_within_2c_time
    value: 260.0
    unit: s
    uncertainty: 26.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; one run: 10 %"
    source: "sec. 3.6.5 (last paragraph)"
    provenance: bench-measured
    conditions:
      <<: *hover_point
      heatsink: true
      heatsink_mass_g: 0.97
      drive_after_80c: off
    notes: "'reduces cooling time by 26.1 %' is 1 - 260 / 352."

  - name: hover_winding_case_peak_difference
    value: 6.0
    unit: degC
    uncertainty: 1.0
    uncertainty_source: estimated
    uncertainty_reason: "printed as a round number from the model curve"
    source: "sec. 3.6.4 (text after Fig. 3.26)"
    provenance: model-derived
    conditions: *hover_point
    notes: "'The windings are predicted to have ... a difference of 6 degC at the peak': the thesis's thermal model, not a measurement."

  # ------------------------------------------------------------------ ch. 4: wings on the load cell
  - name: rigid_wing_resonance_frequency
    value: 21.0
    unit: Hz
    uncertainty: 0.5
    uncertainty_source: estimated
    uncertainty_reason: "frequency swept in 1 Hz steps (10-30 Hz); half a step"
    source: "sec. 4.7 (experimental method paragraph)"
    provenance: bench-measured
    conditions:
      mode: bench
      wing: rigid (original)
      motor_vrms_v: 4.9
      sweep_hz: [10.0, 30.0]
    notes: "Selected by minimum current draw (also maximum flap amplitude). Twist v1 22 Hz, Twist v2 23 Hz (weight differences)."

  - name: t46_rigid_lift_processed
    value: 72.5
    unit: mN
    uncertainty: 7.3
    uncertainty_source: estimated
    uncertainty_reason: >-
      not printed; 10 %: the thesis puts the processed lift 'within 10 % of the estimated values', and test
      systems lose about 10 % of lift over a set of experiments (sec. 5.2)
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment', Lift Original"
    provenance: bench-measured
    conditions: &t46_rigid
      mode: bench
      wing: rigid (original)
      frequency_hz: 21.0
      flap_amplitude_pkpk_deg: 132.0
      pitch_amplitude_deg: 45.0
      stoppers_deg: 45.0
      wings: 1
      averaging_strokes: [5, 125]
    notes: >-
      Mean lift of one wing on the load cell, processed to remove inertial effects (vertical wing motion at
      reversal). The table does not say which of the four drives (4.9, 5.5, 6.2, 7.2 V RMS) it belongs to; the
      21 Hz / 132 deg kinematics are those of sec. 2.4 and Fig. 2.9-2.10, which points to Table 4.6. Equals
      L_correct x simulated lift = 0.9074 x 79.90 mN.

  - name: t46_rigid_lift_raw
    value: 49.0
    unit: mN
    uncertainty: 4.9
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 % (see t46_rigid_lift_processed)"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment Raw', Lift Original"
    provenance: bench-measured
    conditions: *t46_rigid
    notes: "Raw stroke-averaged load-cell lift (inertial artefacts not removed); L_correct raw = 0.6133."

  - name: t46_rigid_power
    value: 2.9411
    unit: W
    uncertainty: 0.29
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 4.6 (sec. 4.7.1), columns 'Scaled Experiment' and 'Raw', Power Original"
    provenance: bench-measured
    conditions: *t46_rigid
    notes: >-
      'Aerodynamic' power of the thesis: measured input power (driver output voltage x current, averaged over the
      same strokes) less the inertial power of separate proof-mass tests (sec. 4.7). It therefore still holds the
      copper and gearbox losses: D_correct = 2.94 / 1.12 = 2.62 'indicates that significant power is consumed by
      the flapping mechanisms' (sec. 4.7.1). Compare with the simulator's electrical power less its inertial part,
      not with its aerodynamic power.

  - name: t46_rigid_drag_processed
    value: 72.5
    unit: mN
    uncertainty: 7.3
    uncertainty_source: estimated
    uncertainty_reason: "not printed; as the lift it equals by construction"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment', Drag Original"
    provenance: model-derived
    conditions: *t46_rigid
    notes: >-
      NOT a drag measurement: the rigid wing's drag distribution is normalised 'so that total lift and drag are
      equal' (sec. 4.7.1, last step of the method), so it equals the lift. Kept as printed, labelled model-derived.

  - name: t46_rigid_drag_raw
    value: 49.0
    unit: mN
    uncertainty: 4.9
    uncertainty_source: estimated
    uncertainty_reason: "not printed; equals the raw lift by construction"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment Raw', Drag Original"
    provenance: model-derived
    conditions: *t46_rigid
    notes: "Normalised to the raw lift (L/D = 1 by construction), not measured."

  - name: t46_twist_v1_lift_processed
    value: 98.1
    unit: mN
    uncertainty: 9.8
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 % (see t46_rigid_lift_processed)"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment', Lift Twist v1"
    provenance: bench-measured
    conditions: &t46_v1
      mode: bench
      wing: flexible Twist v1
      frequency_hz: 22.0
      wings: 1
      averaging_strokes: [5, 125]
    notes: "Flexible wing (the simulator's twist_lift_factor effect); flap amplitude not printed for this wing."

  - name: t46_twist_v1_lift_raw
    value: 67.7
    unit: mN
    uncertainty: 6.8
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment Raw', Lift Twist v1"
    provenance: bench-measured
    conditions: *t46_v1

  - name: t46_twist_v1_power
    value: 2.5532
    unit: W
    uncertainty: 0.26
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 4.6 (sec. 4.7.1), Power Twist v1"
    provenance: bench-measured
    conditions: *t46_v1
    notes: "Input power less inertial power, as t46_rigid_power."

  - name: t46_twist_v2_lift_processed
    value: 85.3
    unit: mN
    uncertainty: 8.5
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment', Lift Twist v2"
    provenance: bench-measured
    conditions: &t46_v2
      mode: bench
      wing: flexible Twist v2
      frequency_hz: 23.0
      wings: 1
      averaging_strokes: [5, 125]

  - name: t46_twist_v2_lift_raw
    value: 55.3
    unit: mN
    uncertainty: 5.5
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 4.6 (sec. 4.7.1), column 'Scaled Experiment Raw', Lift Twist v2"
    provenance: bench-measured
    conditions: *t46_v2

  - name: t46_twist_v2_power
    value: 2.7205
    unit: W
    uncertainty: 0.27
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 4.6 (sec. 4.7.1), Power Twist v2"
    provenance: bench-measured
    conditions: *t46_v2

  - name: t46_rigid_sim_lift
    value: 79.899188
    unit: mN
    uncertainty: 0.8
    uncertainty_source: estimated
    uncertainty_reason: "model output; 1 % for strip count and kinematics fit"
    source: "Table 4.6 (sec. 4.7.1), column 'Simulation', Lift Original"
    provenance: model-derived
    conditions:
      mode: prescribed
      wing: rigid (original)
      frequency_hz: 21.0
      flap_amplitude_pkpk_deg: 132.0
      pitch_amplitude_deg: 45.0
    notes: "The thesis's quasi-steady model on measured kinematics."

  - name: t46_rigid_sim_drag
    value: 114.570124
    unit: mN
    uncertainty: 1.1
    uncertainty_source: estimated
    uncertainty_reason: "model output; 1 %"
    source: "Table 4.6 (sec. 4.7.1), column 'Simulation', Drag Original"
    provenance: model-derived
    conditions:
      mode: prescribed
      wing: rigid (original)
      frequency_hz: 21.0
      flap_amplitude_pkpk_deg: 132.0
      pitch_amplitude_deg: 45.0

  - name: t46_rigid_sim_power
    value: 1.122889
    unit: W
    uncertainty: 0.011
    uncertainty_source: estimated
    uncertainty_reason: "model output; 1 %"
    source: "Table 4.6 (sec. 4.7.1), column 'Simulation', Power Original"
    provenance: model-derived
    conditions:
      mode: prescribed
      wing: rigid (original)
      frequency_hz: 21.0
      flap_amplitude_pkpk_deg: 132.0
      pitch_amplitude_deg: 45.0
    notes: "Aerodynamic power of one wing in the thesis's model."

  - name: t46_rigid_l_correct
    value: 0.9074
    unit: "-"
    uncertainty: 0.09
    uncertainty_source: estimated
    uncertainty_reason: "ratio of a measured lift (10 %) to a model lift"
    source: "sec. 4.7.1 (L_correct = [0.9074, 1.4851, 1.0280]; raw [0.6133, 1.0249, 0.6665])"
    provenance: model-derived
    conditions: *t46_rigid
    notes: "Measured (processed) / simulated lift, rigid wing. Raw: 0.6133. Twist v1 / v2: 1.4851 / 1.0280 (raw 1.0249 / 0.6665)."

  - name: t46_rigid_d_correct
    value: 2.6192
    unit: "-"
    uncertainty: 0.26
    uncertainty_source: estimated
    uncertainty_reason: "ratio of a measured power (10 %) to a model power"
    source: "sec. 4.7.1 (D_correct = [2.6192, 3.7068, 2.8451])"
    provenance: model-derived
    conditions: *t46_rigid
    notes: >-
      Measured power / simulated aerodynamic power (2.9411 / 1.1229). A power ratio that the thesis applies to
      drag; it holds every loss between the driver and the air, not only aerodynamic drag.

  - name: t44_rigid_lift_per_input_power
    value: 14.9
    unit: mN/W
    uncertainty: 1.5
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 % (slopes of two systems with the same wing differed by 8 %, Twist v1 16.5 vs 17.8)"
    source: "Table 4.4 (sec. 4.6.6), Original"
    provenance: bench-measured
    conditions:
      mode: bench
      wing: rigid (original)
      frequency: "resonance + 1 Hz (sec. 4.6.4, the operating frequency)"
      supply_voltage_v: 10.0
      driver_input_amplitudes_v: [0.8, 1.2, 1.6, 2.0, 2.4, 2.8]
      wings: 1
    notes: >-
      Slope of lift against input power ('lift per power fit slope', sec. 4.6.6), earlier system without the
      shaft bearing; lift averaged over strokes 4-14, power over the whole trial, measured separately.

  # ------------------------------------------------------------------ ch. 5-6: the flight vehicle
  - name: total_mass
    value: 3.2
    unit: g
    uncertainty: 0.05
    uncertainty_source: estimated
    uncertainty_reason: "printed to 0.1 g: half the last digit"
    source: "Table 6.1 (m), Table 5.2 (weight 3.2 g), ch. 1 contributions"
    provenance: bench-measured
    conditions: {configuration: vehicle without markers and tether (dampers included per Table 5.2)}
    notes: >-
      Whether 3.2 g includes the dampers, markers or tether is not stated. Sec. 6.3's tether fraction implies a
      flying total of about 5.8 g (see tether_weight_fraction).

  - name: damper_mass_each
    value: 0.63
    unit: g
    uncertainty: 0.005
    uncertainty_source: estimated
    uncertainty_reason: "printed to 0.01 g: half the last digit"
    source: "Table 5.2 (passive stability row), sec. 5.4"
    provenance: bench-measured
    conditions: {count: 2}

  - name: marker_mass_each
    value: 0.15
    unit: g
    uncertainty: 0.005
    uncertainty_source: estimated
    uncertainty_reason: "printed to 0.01 g: half the last digit"
    source: "sec. 6.3 (five 6.5 mm Vicon markers, 0.15 g each)"
    provenance: bench-measured
    conditions: {count: 5, diameter_mm: 6.5}
    notes: "Five markers: 0.75 g carried in every flight of ch. 6."

  - name: tether_mass
    value: 0.35
    unit: g
    uncertainty: 0.005
    uncertainty_source: estimated
    uncertainty_reason: "printed to 0.01 g: half the last digit"
    source: "sec. 6.3 ('the wires and physical tether had a weight of 0.35 g')"
    provenance: bench-measured
    conditions: {}
    notes: "How much of the tether's weight hangs on the vehicle in flight depends on the height; 0.35 g is the whole."

  - name: tether_weight_fraction
    value: 6.0
    unit: "%"
    uncertainty: 0.5
    uncertainty_source: estimated
    uncertainty_reason: "printed as a whole per cent: half the last digit"
    source: "sec. 6.3 ('only 6 % of the total system weight')"
    provenance: bench-measured
    conditions: {}
    notes: >-
      0.35 g / 0.06 = 5.83 g total system weight (5.38-6.36 g over 6.5-5.5 %). Table 6.1's 3.2 g + 0.75 g of
      markers + 0.35 g tether is 4.30 g, for which 0.35 g would be 8.1 %. The thesis does not say what the
      remaining ~1.5 g is (heatsinks are 0.97 g per motor, sec. 3.6.5, but are not said to have flown).

  - name: heatsink_mass_each
    value: 0.97
    unit: g
    uncertainty: 0.005
    uncertainty_source: estimated
    uncertainty_reason: "printed to 0.01 g"
    source: "sec. 3.6.5"
    provenance: bench-measured
    conditions: {count_per_vehicle_if_fitted: 2}

  - name: rigid_wing_assembly_mass
    value: 283.6
    unit: mg
    uncertainty: 0.5
    uncertainty_source: estimated
    uncertainty_reason: "printed to 0.1 mg; scale resolution not stated"
    source: "Table 4.2 (Original, actual weight)"
    provenance: bench-measured
    conditions: {wing: rigid (original), includes: spar pattern, base, flexure, offset, stopper, glue}

  - name: resonant_actuator_mass
    value: 1.316
    unit: g
    uncertainty: 0.0005
    uncertainty_source: estimated
    uncertainty_reason: "printed to 1 mg"
    source: "Table 3.3 (Resonant Actuator weight)"
    provenance: bench-measured
    conditions: {actuator: GM15 gearmotor with spring}

  - name: peak_lift_to_weight
    value: 3.73
    unit: "-"
    uncertainty: 0.05
    uncertainty_source: estimated
    uncertainty_reason: "not printed; printed to two decimals in Table 5.2, 3.7 in Table 6.1; how it was measured is not stated"
    source: "Table 5.2 (weight / payload 3.2 g / 8.72 g, lift to weight 3.73); Table 6.1 and ch. 1 (3.7)"
    provenance: bench-measured
    conditions:
      mode: bench
      wings: 2
      vehicle_mass_g: 3.2
      drive: maximal (not stated)
    notes: >-
      (3.2 + 8.72) g / 3.2 g = 3.725: a peak lift of 11.92 g-force = 116.9 mN for both wings. The drive, supply
      and wing type of that peak are not printed.

  - name: pitch_oscillation_no_dampers
    value: 50.0
    unit: deg
    uncertainty: 15.0
    uncertainty_source: estimated
    uncertainty_reason: "printed as 'on the order of +-50 deg'"
    source: "sec. 5.4"
    provenance: flight-measured
    conditions:
      mode: free
      dampers: false
      frequency_hz: 23.0
    notes: >-
      Amplitude (half peak-to-peak) of the body pitch oscillation at the wing-beat frequency without dampers;
      the dampers (0.63 g each) 'eliminate wing beat oscillations' (Table 5.2). The stroke and mass of that
      observation are not printed.

  - name: open_loop_flight_time
    value: 2.78
    unit: s
    uncertainty: 0.48
    uncertainty_source: printed
    source: "sec. 6.4, Table 6.3 (the text calls it Table 6.4)"
    provenance: flight-measured
    conditions: &flight
      mode: free
      dampers: true
      markers: 5
      marker_mass_g: 0.15
      tether_mass_g: 0.35
      supply_voltage_v: 17.5
      frequency_hz: 23.0
      current_loop: true
      tracking: Vicon 120 Hz
      controller: none (open loop, commanded F_z = weight from the calibration)
    notes: >-
      Mean +- spread of the open-loop trials: 'the system quickly went down due to deflections in roll and pitch'.
      Flight time: time above the initial height from take-off minus 0.25 s (sec. 6.4).

  - name: roll_pd_flight_time
    value: 4.75
    unit: s
    uncertainty: 0.84
    uncertainty_source: printed
    source: "sec. 6.4, Table 6.3"
    provenance: flight-measured
    conditions:
      <<: *flight
      controller: roll PD (P = 0.004, D = 0.002)

  - name: roll_pitch_flight_time
    value: 4.96
    unit: s
    uncertainty: 3.28
    uncertainty_source: printed
    source: "sec. 6.4, Table 6.3"
    provenance: flight-measured
    conditions:
      <<: *flight
      controller: roll PD + pitch P (0.002)
    notes: "Flights often ended by tether interaction; one lasted 10.38 s at the end of the tether."

  - name: full_pid_flight_time
    value: 6.09
    unit: s
    uncertainty: 1.17
    uncertainty_source: printed
    source: "sec. 6.4, sec. 6.5, Table 6.3, eq. 6.19"
    provenance: flight-measured
    conditions:
      <<: *flight
      controller: roll PID, pitch P, altitude PID (eq. 6.19), set point 600 mm
    notes: "Limited by wear (calibration drift) and the tether / small tracking volume (sec. 6.5)."

  - name: full_pid_longest_flight
    value: 11.96
    unit: s
    uncertainty: 0.05
    uncertainty_source: estimated
    uncertainty_reason: "one flight; about one wing beat (275 strokes / 23 Hz = 11.96 s, Table 5.2)"
    source: "sec. 6.5; Table 5.2 (275 wing strokes / 12 s)"
    provenance: flight-measured
    conditions:
      <<: *flight
      controller: roll PID, pitch P, altitude PID (eq. 6.19), set point 600 mm

  - name: open_loop_roll_mse
    value: 873.0
    unit: deg^2
    uncertainty: 90.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %; unit not printed either (deg^2 assumed)"
    source: "Table 6.3, sec. 6.4"
    provenance: flight-measured
    conditions: *flight

  - name: open_loop_pitch_mse
    value: 974.0
    unit: deg^2
    uncertainty: 100.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %; unit assumed deg^2"
    source: "Table 6.3, sec. 6.4"
    provenance: flight-measured
    conditions: *flight

  - name: full_pid_roll_mse
    value: 255.0
    unit: deg^2
    uncertainty: 26.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %; unit assumed deg^2"
    source: "Table 6.3, sec. 6.4"
    provenance: flight-measured
    conditions:
      <<: *flight
      controller: roll PID, pitch P, altitude PID (eq. 6.19), set point 600 mm

  - name: full_pid_pitch_mse
    value: 166.0
    unit: deg^2
    uncertainty: 17.0
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %; unit assumed deg^2"
    source: "Table 6.3, sec. 6.4"
    provenance: flight-measured
    conditions:
      <<: *flight
      controller: roll PID, pitch P, altitude PID (eq. 6.19), set point 600 mm

  # ------------------------------------------------------------------ Table 6.2: damping at hover
  - name: damping_forward_x
    value: 3.0
    unit: mN/(m/s)
    uncertainty: 0.3
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    printed_unit: nM/m/s
    source: "Table 6.2 (X bar), sec. 6.1 (pendulum-measured)"
    provenance: bench-measured
    conditions: &damping
      mode: pendulum
      dampers: true
      frequency_hz: 23.0
      stroke: hover (not printed)
    notes: &damping_unit >-
      Printed unit 'nM/m/s', read as mN/(m/s) = 1e-3 N s/m: a body of 3.2 g then has a velocity time constant
      m / X = 1.1 s; read as N/(m/s) it would be 1.1 ms (no measurable pendulum decay), as nN/(m/s) 1e6 s
      (no damping at all). 'nM' is taken as mN with the letters swapped. Measured 'by recording the damped
      response of the system mounted to a swinging pendulum' (sec. 6.1); whether the pendulum swing was flapping
      at hover amplitude is not stated.

  - name: damping_lateral_y
    value: 4.5
    unit: mN/(m/s)
    uncertainty: 0.45
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    printed_unit: nM/m/s
    source: "Table 6.2 (Y bar), sec. 6.1 (pendulum-measured)"
    provenance: bench-measured
    conditions: *damping
    notes: *damping_unit

  - name: damping_vertical_z
    value: 2.9
    unit: mN/(m/s)
    uncertainty: 0.29
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    printed_unit: nM/m/s
    source: "Table 6.2 (Z bar), sec. 6.1 (pendulum-measured)"
    provenance: bench-measured
    conditions: *damping
    notes: *damping_unit

  - name: damping_roll_l
    value: 4.7e-3
    unit: mN*m/(rad/s)
    uncertainty: 0.5e-3
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 6.2 (L bar, 'calculated following [159]')"
    provenance: model-derived
    conditions: *damping
    notes: "Calculated after Cheng and Deng, not measured."

  - name: damping_pitch_m
    value: 4.0e-3
    unit: mN*m/(rad/s)
    uncertainty: 0.4e-3
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 6.2 (M bar, 'calculated following [159]')"
    provenance: model-derived
    conditions: *damping

  - name: damping_yaw_n
    value: 3.2e-3
    unit: mN*m/(rad/s)
    uncertainty: 0.3e-3
    uncertainty_source: estimated
    uncertainty_reason: "not printed; 10 %"
    source: "Table 6.2 (N bar, 'calculated following [159]')"
    provenance: model-derived
    conditions: *damping
