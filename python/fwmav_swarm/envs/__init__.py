"""Multi-agent environments (PettingZoo): `fwmav_swarm.envs.pollination_v0` (docs/env.md)."""
