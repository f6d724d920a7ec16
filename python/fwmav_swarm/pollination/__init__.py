"""The pollination task and its job (`fwmav-swarm run`, docs/scenarios.md, docs/cli.md).

- `scenario`: the scenario files (schema, validator, loader, generated docs);
- `task`: flowers, visits, cross-pollination, collisions, crashes, burn-out, rewards;
- `wind`: mean wind, gusts and turbulence over the field;
- `allocator`: the baseline policy (a thermal-aware flower allocator on each vehicle's PID stack);
- `stepper`: the per-control-period core shared by `run` and the PettingZoo environment;
- `recording`: HDF5 recording, `summary.json` and plots;
- `run`: the job itself (`prepare`, `run`).
"""
