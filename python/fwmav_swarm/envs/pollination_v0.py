"""PettingZoo pollination environment, version 0 (docs/env.md).

    from fwmav_swarm.envs import pollination_v0
    env = pollination_v0.parallel_env(scenario="hover", max_cycles=230)       # ParallelEnv
    aec = pollination_v0.env(scenario="pollination", **{"swarm.n_vehicles": 4})  # AEC, wrapped
    obs, infos = env.reset(seed=1)
    obs, rewards, terminations, truncations, infos = env.step({a: env.action_space(a).sample() for a in env.agents})

All three take `scenario=` (a shipped name or a path to a scenario YAML file, or a Scenario),
`max_cycles=` (environment steps before truncation; default env.max_cycles or the scenario duration),
`render_mode=` (None, "human": meshcat live view, "rgb_array": an image), `overrides=` (a dict of
dotted scenario keys, as `fwmav-swarm run --set` and `scenario.load_scenario` take), further keyword
overrides (`seed=3`, `n_vehicles=2`, ...) and `calibration=` (a Calibration or calibration.yaml path
to use instead of calibrating; by default each vehicle set is calibrated once per process).
"""
from __future__ import annotations

from pettingzoo.utils import parallel_to_aec, wrappers
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from .pollination import PollinationEnv


def parallel_env(scenario="pollination", max_cycles=None, render_mode=None, overrides=None, **kwargs) -> PollinationEnv:
    """The ParallelEnv (the native form: all agents act together every control period)."""
    return PollinationEnv(scenario=scenario, max_cycles=max_cycles, render_mode=render_mode, overrides=overrides, **kwargs)


def raw_env(scenario="pollination", max_cycles=None, render_mode=None, overrides=None, **kwargs):
    """The AEC form without wrappers: agents act in turn, the engine advances once all have acted."""
    return parallel_to_aec_wrapper(parallel_env(scenario, max_cycles, render_mode, overrides, **kwargs))


def env(scenario="pollination", max_cycles=None, render_mode=None, overrides=None, **kwargs):
    """The AEC form with PettingZoo's standard wrappers (actions clipped to the Box, call order enforced)."""
    e = raw_env(scenario, max_cycles, render_mode, overrides, **kwargs)
    e = wrappers.ClipOutOfBoundsWrapper(e)
    return wrappers.OrderEnforcingWrapper(e)


__all__ = ["env", "parallel_env", "raw_env", "PollinationEnv", "parallel_to_aec"]
