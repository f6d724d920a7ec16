# A first look in under a minute: 4 vehicles, one pad, 12 flowers of one species 1.5-2.5 m away.
# Writes the same outputs as the default scenario (trajectories.png, temperatures.png,
# recording.h5, summary.json) and ends as soon as every flower is pollinated.
name: quick
description: 4 vehicles, one pad, 12 clover flowers close by; ends when all are pollinated.

world:
  field_size_m: [6.0, 6.0]
  wind: {steady_mps: [0.0, 0.0, 0.0]}     # still air

flowers:
  species:
    - {name: clover, radius_m: 0.15, dwell_s: 2.0, pollen_capacity: 3.0, pollen_needed: 1.0}
  patches:
    - {shape: disc, center_m: [4.8, 3.0], radius_m: 0.6, count: 6, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}
    - {shape: disc, center_m: [3.0, 4.8], radius_m: 0.6, count: 6, species: [clover], height_m: [0.2, 0.35], min_spacing_m: 0.3}

hives:
  - {name: pad, position_m: [3.0, 3.0], radius_m: 0.5}

swarm:
  n_vehicles: 4
  heatsink: false
  variation: {enabled: true, seed: null}
  placement: {mode: hive, spacing_m: 0.3, height_m: null}

control:
  policy: baseline
  action_mode: waypoint
  allocator: {return_case_c: 70.0, resume_case_c: 40.0, cool_in_field: true}   # as in pollination.yaml

simulation:
  control_rate_hz: 23.0
  duration_s: 180.0
  seed: 1

task:
  end_when_done: true

output:
  recording_rate_hz: 10.0
