"""simulation.fidelity: averaged (fwmav_swarm.averaged): the averaged model's mean force against the
full engine within its documented error (docs/model.md, "Averaged fidelity"), the same closed-loop
flight as the full engine, the ground and the thermal limit events, and the scenario key."""
import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from fwmav_swarm.averaged import cached_model, map_wrench  # noqa: E402
from fwmav_swarm.control.calibration import measure_commands  # noqa: E402
from fwmav_swarm.envs import pollination_v0  # noqa: E402
from fwmav_swarm.pollination.scenario import ScenarioError  # noqa: E402

OV = {"swarm.n_vehicles": 2, "simulation.threads": 1}


def _pair(max_cycles):
    full = pollination_v0.parallel_env("hover", max_cycles=max_cycles, overrides=OV)
    av = pollination_v0.parallel_env("hover", max_cycles=max_cycles, calibration=full.calibration,
                                     overrides={**OV, "simulation.fidelity": "averaged"})
    return full, av


def test_mean_force_against_full_engine():
    """Random commands (V_pp per wing 35-100 % of the calibrated top, common V_b 2.35-2.65 V), most of
    them partly below the calibrated range: the full engine's stroke-averaged wrench on the load cell
    against the averaged model's. Documented error (docs/model.md): F_z within 2.5 % of the weight,
    tau_x within 50 uN m (of up to ~1100), tau_y within 5 uN m (of up to ~200)."""
    full, _ = _pair(5)
    c = full.calibration
    model = cached_model(full.vehicle, c)
    rng = np.random.default_rng(7)
    own = np.repeat(np.arange(c.n), 8)
    sub = c.subset(own)
    vpp = rng.uniform(0.35, 1.0, (own.size, 2)) * sub.vpp_range[:, :, 1]
    vb = np.repeat(rng.uniform(2.35, 2.65, (own.size, 1)), 2, 1)
    meas = measure_commands(full.vehicle, c, vpp, vb, indices=own)
    pred = map_wrench(sub, vpp, vb, model.low_exponent[own])
    err = pred - meas
    assert np.abs(err[:, 0]).max() < 0.025 * c.weight, err[:, 0] / c.weight
    assert np.abs(err[:, 1]).max() < 50e-6 and np.abs(err[:, 2]).max() < 5e-6
    # the probes found damping (negative) and the near-quadratic fall-off below the range
    assert np.all(np.diagonal(model.force_damping, axis1=1, axis2=2) < 0) and np.all(model.rate_damping < 0)
    assert np.all((model.low_exponent > 1.0) & (model.low_exponent < 2.5))
    # motors off: no force, no current
    off = map_wrench(c, np.zeros((c.n, 2)), np.full((c.n, 2), 2.5), model.low_exponent)
    assert np.all(off == 0.0)


def test_averaged_flight_follows_full():
    """The PID stack takes off and flies to (2, 2, 1) m and (3, 1, 0.75) m at both fidelities (same
    seed and actions): after 8 s the two vehicles are within 3 cm of their full-fidelity positions,
    the case temperatures within 3 K; a landed vehicle rests at its resting height."""
    full, av = _pair(200)
    full.reset(seed=0)
    av.reset(seed=0)
    acts = {"vehicle_0": np.zeros(3, np.float32), "vehicle_1": np.float32([0.5, -0.5, -0.25])}
    for _ in range(184):
        full.step(acts)
        av.step(acts)
    pf, pa = full.stepper.swarm.pos, av.stepper.swarm.pos
    assert np.all(np.linalg.norm(pf - pa, axis=1) < 0.03), (pf, pa)
    assert np.all(np.abs(full.stepper.swarm.T_case - av.stepper.swarm.T_case) < 3.0)
    assert av.stepper.swarm.T_case.min() > 30.0      # it warmed up in flight


def test_averaged_events_and_ground():
    """Drop from 3 m with the motors off: a crash on first contact (above the crash speed); a vehicle
    set down gently rests upright at its resting height; the case limit event above 80 C."""
    from fwmav_swarm.swarm import EVENT_BITS
    _, av = _pair(5)
    av.reset(seed=0)
    s = av.stepper.swarm
    rest = s._rest.copy()
    s.reset(positions=[[1.0, 1.0, 3.0], [2.0, 2.0, rest[1] + 0.002]])
    s.set_drive(vpp=0.0, vb=2.5)
    period = av.stepper.substeps
    for _ in range(40):
        s.step(period)
    assert s.events[0] & EVENT_BITS["crashed"] and not s.events[1] & EVENT_BITS["crashed"]
    assert s.events[1] & EVENT_BITS["landed"] and abs(s.pos[1, 2] - rest[1]) < 1e-12
    # upright: no roll or pitch at all; the yaw it picked up in the 2 mm drop (the fitted map's
    # residual yaw torque at zero drive; 8e-7 rad at the default substep) is kept, not zeroed
    assert s.quat[1, 1] == 0.0 and s.quat[1, 2] == 0.0 and abs(s.quat[1, 3]) < 5e-6
    assert np.array_equal(s.omega[1], [0.0, 0.0, 0.0])
    s.T_case[0] = 81.0
    s.step(period)
    assert s.events[0] & EVENT_BITS["case_limit"] and not s.events[1] & EVENT_BITS["case_limit"]


def test_fidelity_key_validated():
    with pytest.raises(ScenarioError, match="simulation.fidelity"):
        pollination_v0.parallel_env("hover", overrides={**OV, "simulation.fidelity": "fast"})
