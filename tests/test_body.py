"""The 6-DOF body: free fall, damper drag against its analytic solution, ground contact events."""
import math

import numpy as np
import pytest

import fwmav_swarm as fs


def still_vehicle(gravity=True, wing_aero=False, z0=5.0):
    """Default vehicle with the wings held still (motor off, no wing aerodynamics)."""
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=1, mode="free")
    p = s.params(0)
    p.aero_on = int(wing_aero)
    p.motor_connected = 0
    p.gravity_on = int(gravity)
    s.set_params(0, p)
    s.reset(positions=[[0.0, 0.0, z0]])
    return s, v


def test_free_fall_accelerates_at_g():
    s, v = still_vehicle()
    p = s.params(0)
    p.n_damper_plates, p.damper_center, p.damper_normal, p.damper_area = 0, [], [], []
    s.set_params(0, p)
    s.reset(positions=[[0.0, 0.0, 5.0]])
    n_steps = int(round(0.5 / s.dt))
    T = n_steps * s.dt    # the simulated time (whole substeps)
    s.step(n_steps)
    assert s.pos[0, 2] == pytest.approx(5.0 - 0.5 * 9.81 * T ** 2, rel=1e-9)
    assert s.vel_world[0, 2] == pytest.approx(-9.81 * T, rel=1e-9)


def test_damper_drag_matches_quadratic_decay():
    # wings as pure inertias about their shafts: no wing mass swinging against the body
    """Sliding sideways with gravity off, only the two plates facing the motion resist:
    m dv/dt = -1/2 rho C_D (2 A) v^2  =>  v(t) = v0 / (1 + k v0 t). The plates sit at unequal
    heights, so the drag also pitches the body; over the first 5 ms that is negligible."""
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=1, mode="free", wing_model="proof_mass", proof_mass_inertia=1e-7)
    p = s.params(0)
    p.motor_connected, p.gravity_on = 0, 0
    s.set_params(0, p)
    s.reset(positions=[[0.0, 0.0, 5.0]])
    v0 = 2.0
    s.vel[0] = [v0, 0.0, 0.0]
    d = v.p["dampers"]
    m = p.body_mass
    k = 0.5 * v.p["environment"]["air_density"] * d["drag_coefficient"] * 2 * d["plate_side"] ** 2 / m
    n_steps = int(round(0.005 / s.dt))
    T = n_steps * s.dt    # the simulated time (whole substeps)
    s.step(n_steps)
    dv_sim = v0 - s.vel_world[0, 0]
    dv_exact = v0 - v0 / (1 + k * v0 * T)
    assert dv_sim == pytest.approx(dv_exact, rel=1e-2)
    # no rotation: both damper plates' drag acts through the CoM line only in sum (top and bottom)
    assert abs(s.vel_world[0, 1]) < 1e-12


def test_soft_touchdown_lands_and_hard_impact_crashes():
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=2, mode="free")
    for i in range(2):
        p = s.params(i)
        p.motor_connected = 0
        s.set_params(i, p)
    foot = v.p["dampers"]["height_bottom"] - v.p["dampers"]["plate_side"] / 2  # lowest point [m]
    s.reset(positions=[[0, 0, -foot + 0.005], [0, 0, -foot + 2.0]])  # 5 mm and 2 m above the ground
    s.step(int(round(2.0 / s.dt)))
    assert "landed" in s.events_of(0) and "crashed" not in s.events_of(0)
    assert "crashed" in s.events_of(1)
    # resting on the ground: the penalty spring carries the weight at a few mm of compression
    z_foot = s.pos[0, 2] + foot
    assert -0.005 < z_foot < 0.0


def test_ground_friction_stops_sliding():
    s, v = still_vehicle(gravity=True, z0=0.0)
    foot = v.p["dampers"]["height_bottom"] - v.p["dampers"]["plate_side"] / 2
    s.reset(positions=[[0, 0, -foot - 0.0006]])  # resting on its feet
    s.vel[0] = [0.3, 0.0, 0.0]
    s.step(int(round(1.5 / s.dt)))
    assert abs(s.vel_world[0, 0]) < 0.01
    assert 0.0 < s.pos[0, 0] < 0.3
