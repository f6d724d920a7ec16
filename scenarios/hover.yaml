# One vehicle hovering over a small pad: the smallest scenario (controller checks, RL training).
# Two flowers of one species 0.6 m from the pad let a single vehicle complete a cross-pollination
# (pick up at one, deliver to the other). 30 s: shorter than the ~41 s in which a motor case reaches
# 80 °C in a hover (sec. 3.6.4, and the default vehicle's own PID hover, validate hover_case_80c_time),
# so a plain hover from ambient does not end in a burn-out.
name: hover
description: One vehicle, one pad, two flowers; hover and short hops.

world:
  field_size_m: [4.0, 4.0]
  wind: {steady_mps: [0.0, 0.0, 0.0]}     # still air

flowers:
  species:
    - {name: clover, radius_m: 0.15, dwell_s: 2.0, pollen_capacity: 3.0, pollen_needed: 1.0}
  explicit:
    - {position_m: [2.6, 2.0], height_m: 0.4, species: clover}
    - {position_m: [2.0, 2.6], height_m: 0.4, species: clover}

hives:
  - {name: pad, position_m: [2.0, 2.0], radius_m: 0.3}

swarm:
  n_vehicles: 1
  vehicle: thesis_3g2_flight
  heatsink: false
  variation: {enabled: true}
  placement: {mode: hive, spacing_m: 0.3}

control:
  policy: hover          # take off and hold above the start spot at allocator.cruise_height_m (1 m)
  action_mode: waypoint
  allocator: {cruise_height_m: 1.0, cruise_speed_mps: 0.3}

simulation:
  control_rate_hz: 23.0
  duration_s: 30.0
  seed: 0

output:
  recording_rate_hz: 23.0   # every wing beat: one vehicle is cheap to record
