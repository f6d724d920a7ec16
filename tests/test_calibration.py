"""Load-cell calibration (sec. 6.2), its file, its inversion, and the `calibrate` command."""
import numpy as np
import pytest

import fwmav_swarm as fs
from fwmav_swarm.control import calibration as cal
from fwmav_swarm.cli import main


@pytest.fixture(scope="module")
def calib():
    return cal.run_calibration("thesis_3g2", n_vehicles=3, variation_seed=11)


def test_fit_surface_recovers_a_quadratic_by_svd():
    rng = np.random.default_rng(0)
    a = rng.uniform(0.8, 1.4, 12)
    b = rng.uniform(2.4, 2.6, 12)
    c = np.array([0.1, -0.2, 0.3, 0.05, -0.4, 0.7])
    y = cal.basis(a, b) @ c
    got, rms = cal.fit_surface(a, b, y)
    assert np.allclose(got, c, atol=1e-9) and rms < 1e-12


def test_trim_lifts_half_the_weight_per_wing(calib):
    """Each wing alone at its V_trim lifts half the weight (measured again on the load cell)."""
    v = fs.Vehicle.load("thesis_3g2")
    N = calib.n
    vpp = np.zeros((2 * N, 2))
    for i in range(N):
        vpp[2 * i, 0] = calib.v_trim[i, 0]
        vpp[2 * i + 1, 1] = calib.v_trim[i, 1]
    params = cal.vehicle_params(v, N, 11, "bench")
    s = fs.Swarm([v] * 2 * N, mode="bench", params=[params[i // 2] for i in range(2 * N)])
    s.set_drive(vpp=vpp, vb=2.5, freq=23.0, current_loop=True)
    s.step(3000)
    s.reset_accumulators()
    s.step(int(round(20 / 23 / s.dt)))
    lift = s.means()["lc_force"][:, 2]
    assert np.allclose(lift, calib.weight / 2, rtol=0.01)
    assert np.ptp(calib.v_trim) > 0.005  # vehicle-to-vehicle variation is captured


def test_fit_quality_and_physical_trends(calib):
    assert calib.points.shape == (3, 2, 12, 3)
    assert np.all(calib.rms[:, :, 0] < 0.02 * calib.weight / 2)
    # F_z grows with amplitude; tau_x has the sign of the wing side; tau_y grows with V_b (stroke forward)
    fz = calib.points[..., 0].reshape(3, 2, 3, 4)
    assert np.all(np.diff(fz, axis=-1) > 0)
    tx = calib.points[..., 1]
    assert np.all(tx[:, 0] > 0) and np.all(tx[:, 1] < 0)
    ty = calib.points[..., 2].reshape(3, 2, 3, 4)
    assert np.all(ty[:, :, 2] > ty[:, :, 0]) or np.all(ty[:, :, 2] < ty[:, :, 0])


def test_save_load_roundtrip(calib, tmp_path):
    p = tmp_path / "c.yaml"
    calib.save(p)
    c2 = cal.Calibration.load(p)
    assert np.array_equal(c2.coef, calib.coef) and np.array_equal(c2.v_trim, calib.v_trim)
    assert c2.procedure == calib.procedure and c2.variation_seed == 11
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: something else\n")
    with pytest.raises(ValueError):
        cal.Calibration.load(bad)


def test_inversion_roundtrip_saturation_and_report(calib):
    N = calib.n
    trim = calib.trim_wrench()
    w = trim + np.array([2e-3, 1e-4, 2e-5])
    inv = calib.invert(w[:, 0], w[:, 1], w[:, 2])
    assert np.allclose(inv.achieved, w, rtol=1e-6, atol=1e-10)
    assert not inv.saturated.any()
    assert np.allclose(inv.vb[:, 0], inv.vb[:, 1])
    # far beyond the range: clipped, flagged, reported
    inv = calib.invert(np.full(N, 0.2), 0.0, 0.0)
    assert inv.saturated.all() and inv.outside.all()
    assert "saturated" in inv.report()
    assert np.all(inv.vpp <= calib.vpp_range[:, :, 1] + calib.extrapolate_vpp + 1e-12)
    # below the calibrated amplitudes (extrapolated, not saturated)
    inv = calib.invert(trim[:, 0] * 0.9, trim[:, 1], trim[:, 2])
    assert inv.outside.all() and not inv.saturated.any()


def _invert_reference(c, target, iterations=12):
    """Plain Newton with numpy.linalg.solve on the einsum-built Jacobian (the form invert had before
    it was written out), projected onto the same box: the independent reference of the fast form."""
    N = c.n
    vr, br = c.vpp_range, c.vb_range
    lo = np.concatenate([np.maximum(vr[:, :, 0] - c.extrapolate_vpp, 0.0), (br[:, :, 0].max(1) - c.extrapolate_vb)[:, None]], 1)
    hi = np.concatenate([vr[:, :, 1] + c.extrapolate_vpp, (br[:, :, 1].min(1) + c.extrapolate_vb)[:, None]], 1)
    x = np.concatenate([c.v_trim, np.full((N, 1), 2.5)], 1)
    for _ in range(iterations):
        vpp, vb = x[:, :2], np.repeat(x[:, 2:], 2, 1)
        B = cal.basis(vpp, vb)
        Ga, Gb = cal.basis_grad(vpp, vb)
        f = np.einsum("nwqk,nwk->nq", c.coef, B) - target
        J = np.stack([np.einsum("nqk,nk->nq", c.coef[:, 0], Ga[:, 0]), np.einsum("nqk,nk->nq", c.coef[:, 1], Ga[:, 1]),
                      np.einsum("nwqk,nwk->nq", c.coef, Gb)], 2)
        x = np.clip(x + np.linalg.solve(J, -f[..., None])[..., 0], lo, hi)
        half = np.maximum(x[:, :2].max(1), 0.0) / 2
        x[:, 2] = np.clip(x[:, 2], half, 5.0 - half)
    return x


def test_inversion_equals_plain_newton(calib):
    """The written-out Newton step (Cramer's rule, early exit) lands where 12 plain Newton steps with
    a LAPACK solve land, inside the calibrated box and beyond it (clipped)."""
    rng = np.random.default_rng(4)
    trim = calib.trim_wrench()
    for spread in (np.array([2e-3, 1e-4, 2e-5]), np.array([3e-2, 1e-3, 3e-4])):
        w = trim + rng.uniform(-1, 1, (calib.n, 3)) * spread
        inv = calib.invert(w[:, 0], w[:, 1], w[:, 2])
        x = _invert_reference(calib, w)
        assert np.allclose(inv.vpp, x[:, :2], rtol=0, atol=1e-9) and np.allclose(inv.vb[:, 0], x[:, 2], rtol=0, atol=1e-9)


def test_inversion_in_groups_equals_each_group_alone(calib):
    """group_size: copies of the 3 vehicles (a vectorised env's) inverted together give, bitwise, what
    each copy gets alone, though the copies' requests converge after different numbers of steps."""
    rng = np.random.default_rng(5)
    E = 4
    big = calib.subset(np.tile(np.arange(calib.n), E))
    W = calib.weight
    fz = W * rng.uniform(0.6, 1.4, E * calib.n)
    tx, ty = rng.uniform(-3e-4, 3e-4, (2, E * calib.n))
    fz[:3] = W                                   # copy 0 asks for trim: converges first
    got = big.invert(fz, tx, ty, group_size=calib.n)
    for e in range(E):
        r = slice(e * calib.n, (e + 1) * calib.n)
        alone = calib.invert(fz[r], tx[r], ty[r])
        assert np.array_equal(got.vpp[r], alone.vpp) and np.array_equal(got.vb[r], alone.vb), e
    with pytest.raises(ValueError, match="group_size"):
        big.invert(fz, tx, ty, group_size=5)


def test_inversion_cpp_equals_numpy_twin(calib):
    """The C++ Newton iteration (cpp/include/fwmav/inversion.hpp) against its NumPy twin
    (invert(..., reference=True)): requests inside, beyond and below the calibrated range, in groups,
    a vehicle whose Jacobian is singular (flat surfaces: the pseudo-inverse step) and a NaN request."""
    rng = np.random.default_rng(6)
    E = 5
    big = calib.subset(np.tile(np.arange(calib.n), E))
    n = big.n
    W = calib.weight
    fz = W * rng.uniform(0.3, 1.6, n)
    tx, ty = rng.uniform(-5e-4, 5e-4, (2, n))
    for g in (None, calib.n):
        a = big.invert(fz, tx, ty, group_size=g)
        b = big.invert(fz, tx, ty, group_size=g, reference=True)
        for k in ("vpp", "vb", "achieved", "residual"):
            np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=1e-12, atol=1e-15, err_msg=k)
        assert np.array_equal(a.saturated, b.saturated) and np.array_equal(a.outside, b.outside)
        assert a.saturated.any() and not a.saturated.all()
    flat = calib.subset(np.arange(calib.n))
    flat.coef = flat.coef.copy()
    flat.coef[1, :, :, 1:] = 0.0                 # vehicle 1: a wrench that does not depend on the commands
    fzn = np.full(calib.n, W)
    a, b = flat.invert(fzn, 0.0, 0.0), flat.invert(fzn, 0.0, 0.0, reference=True)
    np.testing.assert_allclose(a.vpp, b.vpp, rtol=1e-12)
    np.testing.assert_allclose(a.vb, b.vb, rtol=1e-12)
    assert np.array_equal(a.vpp[1], flat.v_trim[1]) and a.residual[1, 0] > 0.01   # zero step: stays at trim
    fzn[2] = np.nan
    with pytest.raises(ValueError, match="agent 2 is not finite"):
        flat.invert(fzn, 0.0, 0.0)


def test_inverting_and_remeasuring_reproduces_fz_within_5_percent(calib):
    """Issue 3: invert the fit, measure again on the load cell: F_z within 5 % over the range."""
    r = cal.verify_inversion("thesis_3g2", calib, fz_fractions=(0.0, 0.33, 0.67, 1.0))
    assert np.max(np.abs(r["rel_error_fz"])) < 0.05
    # torques come back near the requested ones too (relative to the per-wing roll torque scale)
    scale = np.abs(calib.reference[:, 0, 1]).mean()
    assert np.max(np.abs(r["measured"][:, 1] - r["requested"][:, 1])) < 0.05 * scale


def test_cli_calibrate_writes_file_and_plot(tmp_path, capsys):
    out = tmp_path / "calib.yaml"
    rc = main(["calibrate", "thesis_3g2", "-o", str(out), "--n-vehicles", "1", "--seed", "2", "-q",
               "--vpp-offsets", "0,0.2,0.4", "--vb", "2.45,2.55"])
    assert rc == 0
    c = cal.Calibration.load(out)
    assert c.n == 1 and c.points.shape == (1, 2, 6, 3)
    assert out.with_suffix(".png").stat().st_size > 10000
    assert main(["calibrate", "thesis_3g2", "-o", str(out), "--vb", "2.5", "-q"]) == 2
