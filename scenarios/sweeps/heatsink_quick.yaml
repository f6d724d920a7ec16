# The heatsink question of heatsink_vs_swarm_size.yaml in a few minutes (docs/sweeps.md): the quick
# scenario (scenarios/quick.yaml: 12 clover flowers 1.5-2.5 m from one pad, ends when every flower
# is pollinated, allocator return at a 70 °C case) with 2 and 4 vehicles, without and with the
# heatsinks (0.97 g on each motor: 5.14 g instead of 3.2 g, the case heat capacity doubled), one
# seed: 2 x 2 x 1 = 4 runs. A first look at what a sweep writes (results.parquet, sweep.png), not a
# result: one seed and a small field.
name: heatsink_quick
description: quick scenario, 2 and 4 vehicles, with and without heatsinks, 1 seed (4 runs, a few minutes)
scenario: ../quick.yaml
set:
  simulation.threads: 1            # one engine thread per run: Ray runs one run per core
  output.record: false             # the sweep needs only summary.json
  output.plots: false
grid:
  swarm.n_vehicles: [2, 4]
  swarm.heatsink: [false, true]
seeds: [1]
metrics: [sim_seconds, flowers_pollinated_per_min, peak_case_temp_c, allocator.hot_returns]
plot: {x: swarm.n_vehicles}
retries: 1
