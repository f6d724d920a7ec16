"""The baseline allocator's flight to land (pollination.allocator): it must end in a landing even when
the vehicle cannot come within leg_tolerance_m of its waypoints."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from fwmav_swarm.control.sensing import Measurement
from fwmav_swarm.pollination.allocator import AllocatorParams, BaselineAllocator


def _allocator():
    """One agent and one flower, with the controller and task model reduced to the attributes the
    allocator reads and writes."""
    ctl = SimpleNamespace(n=1, phase=np.zeros(1, np.int64), setpoint=np.zeros((1, 3)), sp_vel=np.zeros((1, 3)),
                          int_att=np.zeros((1, 3)), int_z=np.zeros(1), int_xy=np.zeros((1, 2)))
    flowers = SimpleNamespace(n=1, pos=np.array([[3.0, 0.0, 0.5]]), dwell=np.array([2.0]))
    task = SimpleNamespace(flowers=flowers, alive=np.ones(1, bool), flower_pollinated=np.zeros(1, bool))
    return BaselineAllocator(ctl, task, np.array([[0.0, 0.0, 0.153]]), AllocatorParams(return_case_c=65.0))


def _fly_home(offset_m: float, seconds: float = 60.0, dt: float = 1.0 / 23.0):
    """Sends the agent home from (2, 0, 1 m) and feeds it measurements `offset_m` beside its set
    point (a vehicle held off by a steady offset); returns (state names over time, times, deadline)."""
    a = _allocator()
    start = np.array([2.0, 0.0, 1.0])
    a.ctl.setpoint[0] = start
    a.state[0] = a.OUT
    a._go_home(0, start, 0.0)
    deadline = float(a.deadline[0])
    states, times = [], []
    t = 0.0
    while t < seconds:
        t += dt
        pos = a.ctl.setpoint + [[offset_m, 0.0, 0.0]]
        m = Measurement(t, t, pos, np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)), np.full((1, 2), 66.0),
                        np.zeros((1, 2)))
        a.update(m, t, dt)
        states.append(a.NAMES[a.state[0]])
        times.append(t)
    return states, np.array(times), deadline


def test_a_vehicle_on_its_set_point_lands_before_the_deadline():
    states, times, deadline = _fly_home(0.0)
    assert "land" in states and "pad" in states
    assert times[states.index("land")] < deadline


def test_a_vehicle_held_off_its_waypoints_still_lands_after_the_deadline():
    # 0.2 m beside every waypoint (leg_tolerance_m is 0.12 m): before the return deadline it waited
    # there for ever, heating until its motors burnt out (scenarios/pollination.yaml, seed 1)
    states, times, deadline = _fly_home(0.2)
    assert states[0] == "return"
    assert "land" in states, "never left the return flight"
    # the set point's own path: 2 m at 0.4 m/s and 0.6 m of descent at 0.3 m/s, plus home_margin_s 3 s
    path_s = 2.0 / 0.4 + 0.6 / 0.3
    assert deadline == pytest.approx(path_s + 3.0, rel=1e-12)
    # held at its first waypoint until the deadline, then along the path without waiting at any
    t_land = times[states.index("land")]
    assert deadline + path_s - 0.1 < t_land < deadline + path_s + 0.1
    assert states[-1] == "pad"    # the descent ends at the sensed touch-down height: motors off
