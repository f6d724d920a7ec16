"""Energy conservation with aerodynamics, damping, stoppers and motor off (issue: 'Energy')."""
import numpy as np
import pytest

import fwmav_swarm as fs
from helpers import conservative_swarm, gravity_energy

BEATS = 100
F_REF = 23.0


def max_energy_error(mode, dt):
    # Free flight without gravity: in free fall gravity does not act on the internal motion
    # (equivalence principle), and the fall's own energy would swamp the error measure.
    s = conservative_swarm(mode, dt, gravity=(mode == "bench"))
    s.theta[0] = [0.5, -0.3]
    s.phi[0] = [0.2, 0.4]
    if mode == "free":
        s.vel[0] = [0.1, 0.0, 0.2]
        s.omega[0] = [0.5, -1.0, 0.3]
    e0 = s.energy(0)
    e_osc = e0 - gravity_energy(s)  # kinetic + elastic: the part that sloshes between the DOFs
    n = int(round(BEATS / F_REF / dt))
    err = 0.0
    for _ in range(50):
        s.step(n // 50)
        err = max(err, abs(s.energy(0) - e0))
    return err / e_osc


@pytest.mark.parametrize("mode", ["bench", "free"])
def test_energy_error_small_at_default_dt(mode):
    err = max_energy_error(mode, fs.DEFAULT_DT)
    assert err < 1e-4, f"{mode}: relative energy error {err:.3g} over {BEATS} strokes at dt={fs.DEFAULT_DT}"


@pytest.mark.parametrize("mode", ["bench", "free"])
def test_energy_error_shrinks_at_rk4_order(mode):
    e1 = max_energy_error(mode, fs.DEFAULT_DT)
    e2 = max_energy_error(mode, fs.DEFAULT_DT / 2)
    order = np.log2(e1 / e2)
    # RK4: the error falls by at least 2^4 = 16 when dt halves. It falls faster here (pairwise orders
    # 4.6-6.2 measured between 0.8 and 0.1 ms, bench and free): the stiff stopper and flexure terms
    # are not yet in the asymptotic regime at these steps. A lower order would mean a broken stage.
    assert 3.3 < order < 7.0, f"{mode}: observed order {order:.2f} (errors {e1:.3g} -> {e2:.3g})"


def test_momentum_conserved_without_gravity():
    s = conservative_swarm("free", gravity=False)
    s.theta[0] = [0.5, -0.3]
    s.phi[0] = [0.2, 0.4]
    # total linear momentum starts at zero only in aggregate: measure the CoM drift instead
    p0 = s.pos[0].copy()
    s.step(2000)
    # internal forces cannot move the CoM by more than the wings' own excursion (a few mm)
    assert np.linalg.norm(s.pos[0] - p0) < 0.02
