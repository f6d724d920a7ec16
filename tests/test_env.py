"""PettingZoo environment fwmav_swarm.envs.pollination_v0: PettingZoo's own checks, the action modes,
the observation layout, terminations and truncation, seeding, the calibration cache and input errors.
Small scenario (the hover field, 2-3 vehicles, short episodes) so that the whole file stays quick."""
import functools
import types
import warnings

import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo")
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, seed_test  # noqa: E402

from fwmav_swarm.envs import pollination, pollination_v0  # noqa: E402
from fwmav_swarm.envs.observations import Layout  # noqa: E402
from fwmav_swarm.pollination.scenario import ScenarioError  # noqa: E402

SMALL = dict(scenario="hover", overrides={"swarm.n_vehicles": 2, "simulation.threads": 1})   # one calibration for all tests
pytestmark = pytest.mark.filterwarnings("ignore:Agent's m.* observation space value is")


def small(**kw):
    return pollination_v0.parallel_env(**{**SMALL, **kw})


# ---------------------------------------------------------------------------------------------------- PettingZoo checks
def test_parallel_api():
    parallel_api_test(small(max_cycles=12), num_cycles=30)


def test_parallel_seed():
    parallel_seed_test(functools.partial(small, max_cycles=10), num_cycles=10)


def test_aec_api():
    api_test(pollination_v0.env(max_cycles=10, **SMALL), num_cycles=20)


def test_aec_seed():
    seed_test(functools.partial(pollination_v0.env, max_cycles=8, **SMALL), num_cycles=8)


def test_max_cycles():
    mod = types.SimpleNamespace(parallel_env=functools.partial(pollination_v0.parallel_env, **SMALL),
                                env=functools.partial(pollination_v0.env, **SMALL))
    max_cycles_test(mod)


# ---------------------------------------------------------------------------------------------------- behaviour
def test_waypoint_takeoff_and_hold():
    """Zero action = the field centre at mid-height of env.waypoint_z_m: (2, 2, 1) m on the hover field,
    right above the pad; (0.5, -0.5, -0.25) = (3, 1, 0.75) m. The vehicles take off through the PID
    stack and hold their targets."""
    e = small(max_cycles=305)
    obs, _ = e.reset(seed=0)
    assert e.agents == ["vehicle_0", "vehicle_1"]
    acts = {"vehicle_0": np.zeros(3, np.float32), "vehicle_1": np.float32([0.5, -0.5, -0.25])}
    for _ in range(300):
        obs, rew, term, trunc, info = e.step(acts)
    p = e.stepper.swarm.pos
    assert np.allclose(p[0], [2.0, 2.0, 1.0], atol=0.06), p
    # after the 1.4 m transit the forward error decays slowly (the controller's forward integrator):
    # with the vehicle that flew 0.10 m after 195 periods (the bench model: 0.07 m), less after 300
    assert np.allclose(p[1], [3.0, 1.0, 0.75], atol=0.1), p
    p = p[0]
    assert info["vehicle_0"]["status"] == "airborne"
    sl = e.layout.slices()
    o = obs["vehicle_0"]
    assert o[sl["motors_on"]][0] == 1.0
    # sensed position (normalised) close to the true one, but not equal (mocap noise and latency)
    assert np.allclose(o[sl["position"]], [0.0, 0.0, 0.5], atol=0.04)
    assert not np.array_equal(o[sl["position"]], np.float32([(p[0] - 2) / 2, (p[1] - 2) / 2, p[2] / 2]))
    # the case warms in flight
    assert o[sl["case_temperature"]].min() > 0.0
    for _ in range(5):
        obs, rew, term, trunc, info = e.step(acts)
    assert trunc == {"vehicle_0": True, "vehicle_1": True} and not any(term.values()) and e.agents == []


def test_velocity_mode_takeoff_hold_move_land():
    """velocity mode: a_z > 0 takes a landed vehicle off, the set point moves at a x
    env.velocity_max_mps (0.5 m/s), zero actions hold it, a_z < 0 lands it below touchdown."""
    e = small(max_cycles=600, overrides={**SMALL["overrides"], "control.action_mode": "velocity"})
    e.reset(seed=0)
    assert e.action_space("vehicle_0").shape == (3,)
    sl = e.layout.slices()
    st = e.stepper

    def run(a, n):
        for _ in range(n):
            obs, rew, term, trunc, info = e.step({ag: np.float32(a) for ag in e.agents})
        return obs, info
    run([0, 0, -0.2], 10)                                        # no climb command: stays down
    assert np.all(st.ctl.phase == st.ctl.OFF)
    run([0, 0, 1.0], 46)                                         # 2 s up at 0.5 m/s
    z_sp = st.ctl.setpoint[:, 2].copy()
    assert np.allclose(z_sp - st.home[:, 2], 46 * 0.5 / 23.0 - 0.5 / 23.0, atol=0.03), z_sp
    obs, _ = run([0, 0, 0], 115)                                 # 5 s hold
    p0 = st.swarm.pos.copy()
    assert np.allclose(p0[:, 2], z_sp, atol=0.06) and np.allclose(st.ctl.setpoint[:, 2], z_sp)
    run([0.4, 0, 0], 46)                                          # 0.2 m/s for 2 s: 0.4 m in x
    assert np.allclose(st.ctl.setpoint[:, 0] - p0[:, 0], 0.4, atol=0.03)
    obs, info = run([0, 0, -1.0], 150)                           # down, motors off below touchdown
    assert np.all(st.ctl.phase == st.ctl.OFF)
    assert all(obs[a][sl["motors_on"]][0] == 0.0 for a in obs)
    assert {i["status"] for i in info.values()} <= {"on_hive", "on_ground"}


def test_thermal_guard_lands_hot_vehicles_and_holds_them_until_cooled():
    """env.thermal_guard_c: a policy that only ever commands 'climb' is landed once the sensed
    hotter case reaches the guard (straight down, no sideways motion), held on the ground while a
    case is at or above env.thermal_resume_c, and lets take off again once cooled below it."""
    guard, resume = 31.0, 29.0
    # averaged fidelity: the case takes ~80 s to cool back (it first soaks up the winding's heat)
    e = small(max_cycles=3000, overrides={**SMALL["overrides"], "control.action_mode": "velocity",
                                          "simulation.fidelity": "averaged",
                                          "env.thermal_guard_c": guard, "env.thermal_resume_c": resume})
    e.reset(seed=0)
    st = e.stepper
    landed = retook = 0
    for k in range(3000):
        T = np.max(e._m.T_case, axis=1)                    # what the guard sees: the sensed cases
        off0 = st.ctl.phase == st.ctl.OFF
        e.step({ag: np.float32([0.3, 0.0, 1.0]) for ag in e.agents})
        off1 = st.ctl.phase == st.ctl.OFF
        hot = ~off0 & (T >= guard)
        if hot.any():                                      # overridden: straight down
            assert np.all(st.ctl.sp_vel[hot, :2] == 0.0) and np.all(st.ctl.sp_vel[hot, 2] <= 0.0), k
        held = off0 & (T >= resume)
        assert np.all(off1[held]), k                      # still down while warm
        landed += int(np.sum(~off0 & off1))
        retook += int(np.sum(off0 & ~off1 & (T < resume) & (k > 5)))
        if retook >= 2:
            break
    assert landed >= 2 and retook >= 2, (landed, retook)
    # the scenario check: resume must lie below the guard
    from fwmav_swarm.pollination.scenario import ScenarioError
    with pytest.raises(ScenarioError, match="thermal_resume_c"):
        small(overrides={**SMALL["overrides"], "env.thermal_guard_c": 50.0, "env.thermal_resume_c": 60.0})


def test_flower_rows_useful_first():
    """env.flower_order=useful: the flowers where a visit would do some good come first, nearest first."""
    ov = {**SMALL["overrides"], "env.flower_order": "useful"}
    e = small(max_cycles=5, overrides=ov)
    e.reset(seed=0)
    st = e.stepper
    st.task.flower_pollinated[:] = [True, False]       # the first flower is done: the second comes first
    o = e.obs_builder.observe(e._m, st.home, e._motors_on(), st.task.alive, 0.0)
    fl = o[0, e.layout.slices()["flowers"]].reshape(5, e.layout.flower_width)
    vp = st.task.visit_points
    assert np.allclose(fl[0, :3], vp[1] - st.home[0], atol=1e-6) and fl[0, 6] == 1 and fl[0, 4] == 0
    assert np.allclose(fl[1, :3], vp[0] - st.home[0], atol=1e-6) and fl[1, 6] == 0 and fl[1, 4] == 1
    assert np.all(fl[2:] == 0)


def test_observation_layout_at_reset():
    """Blocks at reset for vehicle 0 on the pad centre (2, 2): the hive below it, the two flowers'
    visit points (flower top + task.hover_height_m) 0.6 m away, the other vehicles one spot away."""
    e = small(max_cycles=5)
    obs, _ = e.reset(seed=0)
    L = e.layout
    assert L == Layout(n_species=1, k_flowers=5, k_vehicles=3)
    o = obs["vehicle_0"]
    assert o.dtype == np.float32 and o.shape == (L.size,) == e.observation_space("vehicle_0").shape
    sl = L.slices()
    z0 = e.stepper.home[0, 2]
    assert np.allclose(o[sl["hive"]], [0.0, 0.0, -z0], atol=1e-6)
    fl = o[sl["flowers"]].reshape(5, L.flower_width)
    vis = fl[:2]
    assert np.allclose(sorted(map(tuple, np.round(vis[:, :3], 4))), [(0.0, 0.6, round(0.6 - z0, 4)), (0.6, 0.0, round(0.6 - z0, 4))])
    # present, not pollinated, full of pollen, useful (a first visit picks up), clover
    assert np.all(vis[:, 3] == 1) and np.all(vis[:, 4] == 0) and np.all(vis[:, 5] == 1) and np.all(vis[:, 6] == 1) \
        and np.all(vis[:, 7] == 1)
    assert np.all(fl[2:] == 0)        # only two flowers: padded, present = 0
    veh = o[sl["vehicles"]].reshape(3, L.vehicle_width)
    assert veh[0, 6] == 1 and np.all(veh[1:] == 0)             # one other vehicle, two empty slots
    assert np.isclose(np.linalg.norm(veh[0, :3]), 0.3, atol=1e-6)   # placement spacing
    assert np.all(o[sl["pollen"]] == 0) and o[sl["time"]][0] == 0
    assert e.state().shape == e.state_space.shape
    assert np.isfinite(e.state()).all()


def test_drive_and_wrench_mappings():
    e = small(max_cycles=3, overrides={"swarm.n_vehicles": 2, "control.action_mode": "drive", "simulation.threads": 1})
    assert e.action_space("vehicle_0").shape == (4,)
    e.reset(seed=0)
    c = e.calibration
    a = np.array([[0.5, -0.5, 1.0, -1.0], [0.0, 0.0, 0.0, 0.0]])
    vpp, vb = e.mapper.commands(a, e._m, e.stepper.ctl, np.array([True, False]), e.stepper.control_dt)
    assert np.allclose(vpp[0], c.v_trim[0] + [0.5, -0.5]) and np.allclose(vb[0], [2.8, 2.2])
    assert np.all(vpp[1] == 0.0)       # a dead agent's motors are off
    w = small(max_cycles=3, overrides={"swarm.n_vehicles": 2, "control.action_mode": "wrench", "simulation.threads": 1})
    w.reset(seed=0)
    a = np.array([[0.2, 0.5, -0.5], [0.0, 0.0, 0.0]])
    vpp, vb = w.mapper.commands(a, w._m, w.stepper.ctl, np.array([True, True]), w.stepper.control_dt)
    ach = w.calibration.wrench(vpp, vb)
    want = np.c_[w.calibration.weight * (1 + a[:, 0] * 0.5), a[:, 1:] * 4e-4]
    assert np.allclose(ach, want, rtol=0.02, atol=2e-6)


def test_burnout_terminates_and_removes_the_agent():
    """A 30 °C burn-out limit at 29.8 °C ambient: drive at full V_pp heats the motors past it; the agent
    is terminated once, gets the burn-out term, and leaves `agents`."""
    e = small(max_cycles=200, overrides={"swarm.n_vehicles": 2, "control.action_mode": "drive", "simulation.threads": 1,
                                         "world.ambient_temperature_c": 29.8, "task.burnout_case_c": 30.0},
              calibration=small(max_cycles=1).calibration)   # the bench calibration does not depend on the ambient
    e.reset(seed=0)
    hot, cold = np.array([1.0, 1.0, 0.0, 0.0], np.float32), np.array([-1.0, -1.0, 0.0, 0.0], np.float32)
    ended = None
    for _ in range(200):
        acts = {a: (hot if a == "vehicle_0" else cold) for a in e.agents}
        obs, rew, term, trunc, info = e.step(acts)
        if term.get("vehicle_0"):
            ended = (rew, info, list(e.agents))
            break
    assert ended is not None, "vehicle_0 never burnt out"
    rew, info, agents = ended
    assert info["vehicle_0"]["status"] == "burnt_out"
    assert rew["vehicle_0"] <= -10.0 + 1e-6
    assert agents == ["vehicle_1"]
    obs, rew, term, trunc, info = e.step({"vehicle_1": cold})
    assert set(obs) == {"vehicle_1"} and set(rew) == {"vehicle_1"}


def test_seeds_change_noise_not_vehicles():
    e = small(max_cycles=20)
    e.reset(seed=1)
    for _ in range(20):
        e.step({a: np.zeros(3, np.float32) for a in e.agents})
    s1 = e.state()
    e.reset(seed=2)
    for _ in range(20):
        e.step({a: np.zeros(3, np.float32) for a in e.agents})
    assert not np.array_equal(s1, e.state())
    e.reset(seed=1)
    for _ in range(20):
        e.step({a: np.zeros(3, np.float32) for a in e.agents})
    assert np.array_equal(s1, e.state())
    assert e.episode_scenario.swarm.variation.seed == 0   # the scenario's vehicles whatever the seed


def test_calibration_cached_per_process():
    a, b = small(max_cycles=2), small(max_cycles=3)
    assert a.calibration is b.calibration
    b.reset(seed=5)
    assert b.calibration is a.calibration


def test_render_rgb_array():
    pytest.importorskip("fwmav_swarm.viz.snapshot")
    e = small(max_cycles=3, render_mode="rgb_array")
    e.reset(seed=0)
    img = e.render()
    assert isinstance(img, np.ndarray) and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3


def test_render_test_all_modes():
    pytest.importorskip("fwmav_swarm.viz.live")
    from pettingzoo.test import render_test
    render_test(functools.partial(pollination_v0.env, max_cycles=6, **SMALL))


# ---------------------------------------------------------------------------------------------------- errors
def test_input_errors():
    with pytest.raises(ValueError, match="render_mode"):
        small(render_mode="ascii")
    with pytest.raises(ValueError, match="max_cycles"):
        small(max_cycles=0)
    with pytest.raises(ScenarioError, match="env.k_flower"):
        small(overrides={"env.k_flower": 3})
    with pytest.raises(ScenarioError, match="control.action_mode"):
        small(overrides={"control.action_mode": "thrust"})
    with pytest.raises(TypeError, match="scenario"):
        pollination_v0.parallel_env(scenario=3)
    e = small(max_cycles=3)
    with pytest.raises(RuntimeError, match="reset"):
        e.step({})
    e.reset(seed=0)
    with pytest.raises(ValueError, match="vehicle_1"):
        e.step({"vehicle_0": np.zeros(3), "vehicle_2": np.zeros(3)})
    with pytest.raises(ValueError, match=r"actions\['vehicle_0'\]"):
        e.step({a: np.zeros(2) for a in e.agents})
    with pytest.raises(ValueError, match="unknown agent"):
        e.step({**{a: np.zeros(3) for a in e.agents}, "drone_9": np.zeros(3)})
    with pytest.raises(ValueError, match="seed"):
        e.reset(seed=-1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert small(max_cycles=2).render() is None   # no render_mode: a warning, no image


def test_module_entry_points():
    assert pollination_v0.parallel_env is not None and callable(pollination_v0.raw_env)
    assert pollination.PollinationEnv.metadata["name"] == "pollination_v0"
    aec = pollination_v0.raw_env(max_cycles=2, **SMALL)
    aec.reset(seed=0)
    assert aec.agents == ["vehicle_0", "vehicle_1"]
