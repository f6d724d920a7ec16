# The thesis's flight vehicle: 3.2 g, two resonant GM15 actuators, 23 Hz (Table 6.1).
# Every parameter: {value, unit, source}. "estimate: ..." marks values the thesis does not give; "bound: ..."
# values of which it gives only a bound (candidates of `diagnose thesis` only: diagnose/candidates.py).
# Units are converted to SI when the file is loaded (fwmav_swarm.units).
name: thesis-3.2g-23Hz
description: Resonant, motor-driven flapping-wing vehicle of the thesis (Table 6.1), rigid wings, crossed dampers.

body:
  total_mass: {value: 3.2, unit: g, source: "Table 6.1 (flight mass, wings and dampers included)"}
  inertia_diag: {value: [1500.0, 450.0, 1130.0], unit: g*mm^2, source: "Table 6.1 (CAD); read as the body without dampers"}
  hinge_height: {value: 10.0, unit: mm, source: "Table 6.1 h_w (vertical wing offset above the CoM)"}
  shaft_lateral_offset: {value: 4.0, unit: mm, source: "estimate: half the spacing of two 6 mm GM15 gearmotors side by side"}
  shaft_forward_offset: {value: 0.0, unit: mm, source: "sec. 6.2 fixture aligns the CoM with the shafts in x"}
  motor_height: {value: -5.0, unit: mm, source: "estimate: centre of each GM15 motor can on its vertical shaft axis (x = shaft_forward_offset, y = +-shaft_lateral_offset), about 15 mm below the shaft's wing hinge at h_w: gearbox above, motor can below (Fig. 5.8)"}

dampers:
  enabled: {value: true, unit: "-", source: "sec. 5.4 (two crossed dampers)"}
  plate_side: {value: 95.0, unit: mm, source: "sec. 5.4"}
  mass_each: {value: 0.63, unit: g, source: "sec. 5.4, Table 5.2"}
  height_top: {value: 65.0, unit: mm, source: "sec. 5.4 (above the CoM)"}
  height_bottom: {value: -105.0, unit: mm, source: "sec. 5.4 (below the CoM)"}
  drag_coefficient: {value: 1.28, unit: "-", source: "estimate: flat plate normal to the flow, Re ~ 1e3-1e4"}

wing:
  length: {value: 70.0, unit: mm, source: "Table 6.1 R"}
  offset: {value: 35.0, unit: mm, source: "Table 6.1 d_w"}
  mean_chord: {value: 20.5, unit: mm, source: "sec. 4.7"}
  r2_hat: {value: 0.54, unit: "-", source: "sec. 4.5, Fig. 4.8 (second moment of area)"}
  n_strips: {value: 3, unit: "-", source: "estimate: chosen by the strip-convergence test (Gauss-Jacobi strips: mean lift and aerodynamic power within 0.05 % of 32 strips, flap and pitch amplitude in free flight within 0.1 %; docs/performance.md)"}
  pitch_axis_fraction: {value: 0.0, unit: "-", source: "estimate: the flexure pivots at the leading-edge spar (sec. 2.2, 5.3)"}
  cop_fraction: {value: 0.5, unit: "-", source: "estimate: forces at mid-chord, where eq. 2.9 evaluates U"}
  plate_mass: {value: 0.085, unit: g, source: "estimate: membrane and chord spars of the rigid wing (Table 4.2 spar pattern 93 mg less the LE rod)"}
  spar_mass: {value: 0.030, unit: g, source: "estimate: leading-edge rod along the span"}
  hub_inertia: {value: 6.0e-8, unit: kg*m^2, source: "estimate: base, flexure, stopper (61 mg) near r = d_w and the offset rod (Table 4.2)"}

actuator:
  gear_ratio: {value: 25.0, unit: "-", source: "Table 3.1 (GM15 25:1 plastic planetary)"}
  gear_efficiency: {value: 0.6, unit: "-", source: "sec. 3.4 (plastic gearbox 60 %, up to 68.8 %)"}
  winding_resistance: {value: 12.5, unit: ohm, source: "bound: sec. 3.6.2 gives only R > 12.5 Ohm at 25 °C; the bound taken"}
  motor_constant: {value: 9.44e-4, unit: N*m/A, source: "estimate: stall torque 6.8 N mm at 6 V (Table 3.1) = eta N k_a V / R"}
  rotor_inertia: {value: 1.02e-9, unit: kg*m^2, source: "estimate: fitted to Table 3.2 (fwmav-swarm validate, check table3.2_rotor_inertia): proof-mass fit with b_m = 1.0e-5 N m s/rad and proof mass 5.6e-7 kg m^2, dominated by the resonant column (+-7 % from its torque spread)"}
  unloaded_current: {value: 63.7, unit: mA, source: "sec. 3.2.1 (mean of 50 motors at 6 V)"}
  gearbox_current: {value: 6.0, unit: mA, source: "sec. 3.2.1 (mean added draw at 3 V)"}
  spring_stiffness: {value: 18.0, unit: N*mm/rad, source: "Table 5.1, Table 6.1"}
  supply_voltage: {value: 17.5, unit: V, source: "sec. 6.2 (flight driver supply; 10 V on the bench)"}

flexure:
  stiffness: {value: 2.5e-4, unit: N*m/rad, source: "estimate: aerodynamic pitch moment (~1e-3 N m) holds the wing on the stoppers mid-stroke"}
  damping: {value: 1.0e-7, unit: N*m*s/rad, source: "estimate: small structural damping of the Kapton flexure"}
  stopper_angle: {value: 45.0, unit: deg, source: "sec. 2.4"}
  stopper_stiffness: {value: 0.05, unit: N*m/rad, source: "estimate: stiff contact (about 3 ms contact period), a few degrees of overtravel"}
  stopper_restitution: {value: 0.05, unit: "-", source: "estimate: nearly plastic; the rebound is the stopper_rebound effect"}

thermal:
  C1: {value: 0.057, unit: J/K, source: "Table 3.5 tuned"}
  C23: {value: 0.381, unit: J/K, source: "Table 3.5 tuned"}
  C23_heatsink: {value: 0.762, unit: J/K, source: "sec. 3.6.4 (about doubled by the heatsink)"}
  R12: {value: 33.29, unit: K/W, source: "Table 3.5 tuned, eq. 3.5 at zero speed"}
  R12_min: {value: 1.0, unit: K/W, source: "sec. 3.6.4 (fit bounds 1 K/W up to the estimate)"}
  R4: {value: 154.76, unit: K/W, source: "Table 3.5 tuned"}
  R_fin: {value: 467.38, unit: K/W, source: "Table 3.5 tuned"}
  heatsink: {value: false, unit: "-", source: "sec. 3.6.5 (optional 0.97 g heatsink on each motor)"}
  heatsink_mass_each: {value: 0.97, unit: g, source: "sec. 3.6.5 ('The total weight was 0.97 g per motor'); two motors: 1.94 g on the body when fitted, at each motor (body.motor_height)"}
  speed_filter_tau: {value: 0.1, unit: s, source: "estimate: effective speed averaged over about two wing beats"}
  case_limit: {value: 80.0, unit: degC, source: "sec. 3.6.4"}
  winding_limit: {value: 105.0, unit: degC, source: "sec. 3.6.4"}
  T0: {value: 25.0, unit: degC, source: "sec. 3.6.2"}

environment:
  air_density: {value: 1.2, unit: kg/m^3, source: "estimate: sea level, 20 °C"}
  gravity: {value: 9.81, unit: m/s^2, source: "standard"}
  ambient_temperature: {value: 25.0, unit: degC, source: "sec. 3.6 (room temperature)"}

ground:
  stiffness: {value: 50.0, unit: N/m, source: "estimate: per contact point, soft landing pad"}
  damping: {value: 0.5, unit: N*s/m, source: "estimate: per contact point, well damped"}
  friction: {value: 0.6, unit: "-", source: "estimate: plastic on wood"}
  crash_speed: {value: 1.0, unit: m/s, source: "estimate: impact speed that breaks a wing or flexure"}

# Flight payload (sec. 6.3): what the tracked, tethered flights carried beyond the Table 6.1 vehicle.
# Added to the non-flapping body (mass, CoM, inertia; engine_params.body_rigid via
# vehicle.payload_parts). This file is the bench vehicle of Table 6.1: no markers, no tether, no extra
# mass. The flight configuration is thesis_3g2_flight.yaml.
payload:
  marker_count: {value: 0, unit: "-", source: "Table 6.1 vehicle without tracking markers (flights: 5, sec. 6.3)"}
  marker_mass_each: {value: 0.15, unit: g, source: "sec. 6.3 (five 6.5 mm markers, 0.15 g each)"}
  marker_radius: {value: 20.0, unit: mm, source: "estimate: markers spread around the body for tracking (Fig. 6.7), about the half-width of the motor frame plus the 6.5 mm marker; evenly spaced in the horizontal plane"}
  marker_height: {value: 10.0, unit: mm, source: "estimate: on the frame at the wing-hinge height h_w (Table 6.1), above the dampers' CoM"}
  tether_attached: {value: false, unit: "-", source: "Table 6.1 vehicle, no tether (flights: tethered, sec. 6.3)"}
  tether_mass: {value: 0.35, unit: g, source: "sec. 6.3 (wires and physical tether, 0.35 g)"}
  tether_height: {value: -20.0, unit: mm, source: "estimate: the wires leave the frame below the motors and hang to the ground; their weight is lumped at the attachment, 20 mm below the CoM"}
  extra_mass: {value: 0.0, unit: g, source: "sec. 6.3's '6 % of the total system weight' implies 5.83 g, 1.5 g more than 3.2 g + markers + tether; unknown, 0 here (a diagnosis candidate)"}
  extra_height: {value: 0.0, unit: mm, source: "estimate: unknown mass lumped at the CoM"}

variation:
  unloaded_current_std: {value: 8.1, unit: mA, source: "sec. 3.2.1"}
  gearbox_current_std: {value: 6.5, unit: mA, source: "sec. 3.2.1"}
  no_load_speed_std_fraction: {value: 0.07, unit: "-", source: "estimate: 2450 +- 350 rpm read as +-2 sigma (sec. 3.2.1, Table 3.1)"}

# Effects beyond the thesis's baseline model (fwmav-swarm effects). The flight vehicle has the
# thesis's own thermal discoveries switched on; everything else is off.
effects:
  winding_temp_coeff: {enabled: true}
  bushing_friction_heat: {enabled: true}
  speed_dependent_convection: {enabled: true}
