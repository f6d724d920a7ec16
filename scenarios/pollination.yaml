# The default pollination scenario: 20 vehicles from one hive pollinate 120 flowers of two species
# in four patches around it. Every key is documented in docs/scenarios.md (units in the key names).
#
# Why these numbers (the vehicle that flew, thesis_3g2_flight: 3.2 g, 23 Hz, docs/real-vehicle.md):
# - it hovers on about 0.24 A, so a motor case goes from 25 to 80 °C in about 41 s (sec. 3.6.4, the
#   thesis's measurement, which validate's hover_case_80c_time checks), and the winding still heats
#   the case by ~4 K after the motors stop; on the pad the case cools with C23 x R4 = 0.381 J/K x
#   155 K/W = 59 s. The allocator flies home so as to land before 70 °C (its estimate of the flight
#   home at the sensed heating rate) and takes off again below 40 °C: ~20 s of flight per ~70 s cycle.
# - so the flowers sit close to the pad: four patches whose centres are 2.2 m from the hive's centre
#   (1.2 m from the pad's edge, ~3 s at 0.4 m/s), leaving ~10 s per sortie for 2-3 visits.
# - wing span 2 x (35 + 70) mm = 0.21 m: flowers at least 0.3 m apart, so a vehicle dwelling at
#   one flower does not overlap the next; vehicles start 0.3 m apart on the pad.
# - the run ends once every flower is pollinated (task.end_when_done), at the latest after 600 s.
name: pollination
description: 20 vehicles, one hive, 120 flowers of two species (clover, phacelia) in four patches.

world:
  field_size_m: [12.0, 12.0]        # 12 m x 12 m meadow; the hive in the middle
  air_density_kg_m3: 1.2            # sea level, 20 °C
  ambient_temperature_c: 25.0       # the thesis's room temperature (its thermal data)
  wind:
    steady_mps: [0.1, 0.0, 0.0]     # a light breeze: well below the 0.5 m/s cruise speed
    gusts: {enabled: false}
    turbulence: {enabled: true, intensity_mps: 0.05, length_scale_m: 2.0, time_scale_s: 3.0, n_modes: 32}

flowers:
  species:
    # visit radius 0.15 m: a hover held within +-0.1 m plus margin; dwell 2 s = 46 wing beats
    # (bees spend 1-5 s per flower); each flower can give pollen 3 times; one delivery pollinates.
    - {name: clover, radius_m: 0.15, dwell_s: 2.0, pollen_capacity: 3.0, pollen_needed: 1.0}
    - {name: phacelia, radius_m: 0.15, dwell_s: 2.5, pollen_capacity: 3.0, pollen_needed: 1.0}
  patches:
    # clover is low (0.2-0.35 m), phacelia taller (0.45-0.7 m); 30 flowers per 1.1 m disc, the discs
    # 2.2 m from the hive centre (1.2 m from the pad's edge): the vehicle that flew has ~20 s of flight
    # per cooling cycle (see the header), so the flowers must be close to the pad
    - {shape: disc, center_m: [3.8, 6.0], radius_m: 1.1, count: 30, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: disc, center_m: [8.2, 6.0], radius_m: 1.1, count: 30, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: disc, center_m: [6.0, 8.2], radius_m: 1.1, count: 30, species: [phacelia], height_m: [0.45, 0.7], min_spacing_m: 0.3}
    - {shape: rect, center_m: [6.0, 3.8], size_m: [2.4, 1.6], count: 30, species: [phacelia, clover], fractions: [0.5, 0.5], height_m: [0.2, 0.7], min_spacing_m: 0.3}
hives:
  # 1.0 m pad: 0.3 m hexagonal spots hold 37 vehicles (20 needed); vehicles land here to cool
  - {name: hive, position_m: [6.0, 6.0], radius_m: 1.0}

swarm:
  n_vehicles: 20
  vehicle: thesis_3g2_flight        # the vehicle that flew (docs/real-vehicle.md); thesis_3g2: the bench model
  heatsink: false                   # no heatsink: short sorties, thermal-aware returns
  variation: {enabled: true, seed: null}   # motor spreads of sec. 3.2.1, drawn from simulation.seed
  placement: {mode: hive, spacing_m: 0.3, height_m: null}   # resting on the pad

control:
  policy: baseline                  # scripted, thermal-aware allocator on the per-agent PID stack
  action_mode: waypoint
  pid: {}                           # the controller's default gains (fwmav_swarm.control.pid.Gains)
  sensing: {}                       # default mocap / IMU model
  allocator:
    return_case_c: 70.0             # land before 70 °C: the winding still heats the case ~5-8 K after landing
    resume_case_c: 40.0             # ~70 s on the ground from 75 °C (case time constant C23 R4 = 59 s)
    cool_in_field: true             # land to cool beside the flowers: no transit to the hive per cycle
    cruise_height_m: 1.0            # above the tallest flower (0.7 m) + hover height (0.2 m)
    cruise_speed_mps: 0.4           # below the ~0.5 m/s the vehicle can fly

simulation:
  dt_s: 3.0e-4                      # largest substep: 145 per 23 Hz control period, dt = 0.29985 ms (docs/scenarios.md)
  control_rate_hz: 23.0             # one control update per wing beat (sec. 6.3)
  duration_s: 600.0                 # 10 min: ~6 sortie-and-cool cycles per vehicle
  seed: 1

task:
  end_when_done: true              # stop once every flower is pollinated (summary.json end_reason)
  hover_height_m: 0.2               # CoM 0.2 m above the flower top: bottom dampers clear it by 5 cm
  vertical_tolerance_m: 0.15
  visit_speed_max_mps: 0.15         # "hovering": well below the 0.4 m/s transit speed
  vehicle_pollen_capacity: 4.0
  pickup_units: 1.0
  deliver_units: 1.0
  collision_radius_m: null          # half the wing span, 0.105 m
  collision_ends_vehicle: false     # the engine has no contact physics between vehicles: counted and penalised
  impact_speed_mps: null            # the vehicle file's 1 m/s (breaks a wing or flexure)
  burnout_case_c: null              # the vehicle file's 80 °C case limit (sec. 3.6.4)
  reward: {pollination: 10.0, delivery: 1.0, pickup: 0.2, visit: 0.1, collision: -1.0, crash: -10.0,
           burnout: -10.0, energy: -0.01, thermal: -0.01, thermal_soft_c: 70.0, alive: 0.0}

output:
  out_dir: null                     # runs/pollination-<timestamp>
  record: true
  recording_rate_hz: 10.0           # 6000 frames in 10 min; 23 Hz control rounded to every 2nd period
  format: hdf5
  compression: gzip
  record_wings: true
  summary: true
  plots: true
