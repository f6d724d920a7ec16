# A large field: 240 vehicles from four hives over a 40 m x 40 m field with 1200 flowers of three
# species in 16 patches (four around each hive, 3-5 m away, as in the default scenario).
# Each hive pad (1.4 m radius) holds 85 vehicles at 0.3 m spacing; 60 start on each.
# Runtime: 240 vehicles x 5000 substeps per simulated second ~ 1.2e6 vehicle-substeps/s, about
# 10x the engine's speed on 2 cores (docs/performance.md): 180 s simulated take ~30 min.
name: large_field
description: 240 vehicles, four hives, 1200 flowers of three species in 16 patches.

world:
  field_size_m: [40.0, 40.0]
  wind:
    steady_mps: [0.15, 0.05, 0.0]
    gusts: {enabled: true, rate_hz: 0.02, speed_mps: 0.25, duration_s: 4.0}
    turbulence: {enabled: true, intensity_mps: 0.05, length_scale_m: 3.0, time_scale_s: 4.0}

flowers:
  species:
    - {name: clover, radius_m: 0.15, dwell_s: 2.0, pollen_capacity: 3.0, pollen_needed: 1.0}
    - {name: phacelia, radius_m: 0.15, dwell_s: 2.5, pollen_capacity: 3.0, pollen_needed: 1.0}
    - {name: borage, radius_m: 0.15, dwell_s: 3.0, pollen_capacity: 4.0, pollen_needed: 1.0}
  patches:
    # around hive A (10, 10)
    - {shape: disc, center_m: [6.0, 10.0], radius_m: 2.0, count: 75, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: disc, center_m: [14.0, 10.0], radius_m: 2.0, count: 75, species: [phacelia], height_m: [0.45, 0.7], min_spacing_m: 0.3}
    - {shape: disc, center_m: [10.0, 6.0], radius_m: 2.0, count: 75, species: [borage], height_m: [0.4, 0.6], min_spacing_m: 0.3}
    - {shape: disc, center_m: [10.0, 14.0], radius_m: 2.0, count: 75, species: [clover, phacelia, borage], height_m: [0.2, 0.7], min_spacing_m: 0.3}
    # around hive B (30, 10)
    - {shape: disc, center_m: [26.0, 10.0], radius_m: 2.0, count: 75, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: disc, center_m: [34.0, 10.0], radius_m: 2.0, count: 75, species: [phacelia], height_m: [0.45, 0.7], min_spacing_m: 0.3}
    - {shape: disc, center_m: [30.0, 6.0], radius_m: 2.0, count: 75, species: [borage], height_m: [0.4, 0.6], min_spacing_m: 0.3}
    - {shape: disc, center_m: [30.0, 14.0], radius_m: 2.0, count: 75, species: [clover, phacelia, borage], height_m: [0.2, 0.7], min_spacing_m: 0.3}
    # around hive C (10, 30)
    - {shape: disc, center_m: [6.0, 30.0], radius_m: 2.0, count: 75, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: disc, center_m: [14.0, 30.0], radius_m: 2.0, count: 75, species: [phacelia], height_m: [0.45, 0.7], min_spacing_m: 0.3}
    - {shape: disc, center_m: [10.0, 26.0], radius_m: 2.0, count: 75, species: [borage], height_m: [0.4, 0.6], min_spacing_m: 0.3}
    - {shape: disc, center_m: [10.0, 34.0], radius_m: 2.0, count: 75, species: [clover, phacelia, borage], height_m: [0.2, 0.7], min_spacing_m: 0.3}
    # around hive D (30, 30)
    - {shape: rect, center_m: [26.0, 30.0], size_m: [3.0, 4.0], count: 75, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: rect, center_m: [34.0, 30.0], size_m: [3.0, 4.0], count: 75, species: [phacelia], height_m: [0.45, 0.7], min_spacing_m: 0.3}
    - {shape: rect, center_m: [30.0, 26.0], size_m: [4.0, 3.0], count: 75, species: [borage], height_m: [0.4, 0.6], min_spacing_m: 0.3}
    - {shape: rect, center_m: [30.0, 34.0], size_m: [4.0, 3.0], count: 75, species: [clover, phacelia, borage], height_m: [0.2, 0.7], min_spacing_m: 0.3}

hives:
  - {name: hive_a, position_m: [10.0, 10.0], radius_m: 1.4}
  - {name: hive_b, position_m: [30.0, 10.0], radius_m: 1.4}
  - {name: hive_c, position_m: [10.0, 30.0], radius_m: 1.4}
  - {name: hive_d, position_m: [30.0, 30.0], radius_m: 1.4}

swarm:
  n_vehicles: 240
  vehicle: thesis_3g2_flight
  heatsink: false
  variation: {enabled: true}
  placement: {mode: hive, spacing_m: 0.3}   # round robin over the four hives: 60 each

control:
  policy: baseline
  action_mode: waypoint
  allocator: {return_case_c: 70.0, resume_case_c: 40.0, cruise_height_m: 1.0, cruise_speed_mps: 0.4, cool_in_field: true}

simulation:
  control_rate_hz: 23.0
  duration_s: 180.0
  seed: 3

task:
  end_when_done: true               # stop once every flower is pollinated

output:
  recording_rate_hz: 2.0        # 240 vehicles: keep the recording a few hundred MB at most
  record_wings: false
