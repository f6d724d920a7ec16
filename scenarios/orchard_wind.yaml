# An apple orchard in gusty wind: 6 rows of 8 trees, rows 3.5 m apart, trees 2 m apart in the row
# (a high-density orchard), 4 open flowers per tree within a 0.6 m canopy at 1.5-2.5 m height.
# Apple is self-incompatible: orchards interplant a pollinizer (here crab apple) every few rows;
# pollen only counts on a flower of the same species, so the species alternate by row as
# apple, apple, crab_apple (cycled).
#
# Wind: the vehicle's ~0.5 m/s cruise speed limits the wind it can fly in; rows shelter the
# aisles, so the steady wind is 0.2 m/s along the rows with 1-cosine gusts up to 0.4 m/s (every
# ~20 s, 3 s long) and canopy turbulence of 0.08 m/s RMS with a 1.5 m length scale (tree size).
# Trips are long (up to ~11 m each way, ~30 s at 0.4 m/s) and the cruise height is 3 m above the
# canopy, so the vehicles carry the heatsink (sec. 3.6.5: doubles the case heat capacity, about
# doubling the time to 80 °C at the same current). Its 0.97 g per motor is on the body too (5.14 g
# vehicles), so they hover on more current: docs/sweeps.md measures what that leaves of the gain.
name: orchard_wind
description: 30 vehicles with heatsinks, one hive in the central aisle, 192 apple and crab-apple flowers on 48 trees, gusty wind.

world:
  field_size_m: [24.0, 24.0]
  ambient_temperature_c: 20.0            # a spring day in bloom
  wind:
    steady_mps: [0.2, 0.0, 0.0]          # along the rows (+x)
    gusts: {enabled: true, rate_hz: 0.05, speed_mps: 0.4, duration_s: 3.0, direction_deg: null,
            direction_spread_deg: 30.0, vertical_fraction: 0.1}
    turbulence: {enabled: true, intensity_mps: 0.08, length_scale_m: 1.5, time_scale_s: 2.0, n_modes: 48}

flowers:
  species:
    # larger visit radius than in the meadow: blossoms cluster, the canopy is 0.6 m across
    - {name: apple, radius_m: 0.15, dwell_s: 2.0, pollen_capacity: 3.0, pollen_needed: 1.0}
    - {name: crab_apple, radius_m: 0.15, dwell_s: 2.0, pollen_capacity: 5.0, pollen_needed: 1.0}
  patches:
    - shape: rows
      center_m: [12.0, 12.0]
      angle_deg: 0.0                     # rows along x
      n_rows: 6
      row_spacing_m: 3.5
      plants_per_row: 8
      plant_spacing_m: 2.0
      flowers_per_plant: 4
      canopy_radius_m: 0.6
      height_m: [1.5, 2.5]
      species: [apple, apple, crab_apple]
      species_by_row: true
      min_spacing_m: 0.25

hives:
  # in the central aisle (rows at y = 10.25 and 13.75, canopies to +-0.6 m): 1.1 m pad, 55 spots at 0.3 m
  - {name: hive, position_m: [12.0, 12.0], radius_m: 1.1}

swarm:
  n_vehicles: 30
  vehicle: thesis_3g2_flight
  heatsink: true
  variation: {enabled: true}
  placement: {mode: hive, spacing_m: 0.3}

control:
  policy: baseline
  action_mode: waypoint
  allocator: {return_case_c: 62.0, resume_case_c: 38.0, cruise_height_m: 3.0, cruise_speed_mps: 0.4, cool_in_field: true}

simulation:
  control_rate_hz: 23.0
  duration_s: 600.0
  seed: 2

task:
  end_when_done: true                    # stop once every flower is pollinated
  visit_speed_max_mps: 0.2               # gusts shake the hover: a slightly looser "slow enough"
  vertical_tolerance_m: 0.2

output:
  recording_rate_hz: 5.0
