# Pollination rate against swarm size, with and without the heatsink (docs/sweeps.md shows the result).
#
# The question: the heatsink doubles the motor case's heat capacity (sec. 3.6.5: 83 s instead of 41 s
# to 80 °C at the thesis's hover current), so a vehicle could fly longer sorties before its
# thermal-aware return, but it weighs 0.97 g per motor: the vehicle is 61 % heavier (3.2 -> 5.14 g,
# the mass on the body at the motors), so it draws more current and heats its windings more. Does a
# swarm pollinate faster with heatsinks, and how does that change with the number of vehicles?
#
# Sized for a shared 2-core machine (well under 30 min): the default pollination field (120 flowers
# in four patches 2.5-4 m from the hive, scenarios/pollination.yaml), 180 s simulated instead of
# 600 s (long enough for two hot returns per vehicle: the allocator lands a vehicle to cool at a 70 °C case),
# 2, 4 and 8 vehicles, two seeds each (field layout, wind, sensor noise and motor variation change
# with the seed): 3 x 2 x 2 = 12 runs. The rate is flowers_pollinated_per_min over the 180 s.
name: heatsink_vs_swarm_size
description: flowers pollinated per minute vs swarm size (2, 4, 8 vehicles), with and without heatsinks; 180 s, 2 seeds
scenario: ../pollination.yaml
set:
  simulation.duration_s: 180.0
  simulation.threads: 1            # one engine thread per run: Ray runs one run per core
  output.record: false             # the sweep needs only summary.json
  output.plots: false
grid:
  swarm.n_vehicles: [2, 4, 8]
  swarm.heatsink: [false, true]
seeds: [1, 2]
metrics: [flowers_pollinated_per_min, peak_case_temp_c, allocator.hot_returns]
plot: {x: swarm.n_vehicles}
retries: 1
