"""Shared set-ups for the tests."""
import signal

import numpy as np

import fwmav_swarm as fs


def conservative_swarm(mode="bench", dt=fs.DEFAULT_DT, gravity=True, z0=100.0):
    """The default vehicle with aerodynamics (wings and dampers), damping, stoppers and the motor off."""
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=1, mode=mode, dt=dt)
    p = s.params(0)
    p.n_damper_plates, p.damper_center, p.damper_normal, p.damper_area = 0, [], [], []
    p.aero_on, p.b_w, p.b_m, p.stoppers_on, p.motor_connected = 0, 0.0, [0.0, 0.0], 0, 0
    p.gravity_on = int(gravity)
    s.set_params(0, p)
    s.reset(positions=[[0.0, 0.0, z0]])
    return s


def gravity_energy(s):
    """Gravitational part of the energy at the current state (for normalising errors)."""
    p = s.params(0)
    g_on = p.gravity_on
    p.gravity_on = 0
    s.set_params(0, p)
    e_no_g = s.energy(0)
    p.gravity_on = g_on
    s.set_params(0, p)
    return s.energy(0) - e_no_g


def settle_bench(vehicle=None, n=1, vpp=2.2, freq=22.0, seconds=0.8, dt=fs.DEFAULT_DT, **kw):
    v = vehicle or fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=n, mode="bench", dt=dt, **kw)
    s.set_drive(vpp=vpp, vb=2.5, freq=freq)
    s.step(int(round(seconds / dt)))
    return s


def load_example(name: str):
    """Imports examples/<name>.py as a module (the examples are scripts, not part of the package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def sigint_default():
    """preexec_fn for a subprocess that a test interrupts with SIGINT: the default disposition, so that
    its Python turns SIGINT into KeyboardInterrupt even when the test run itself was started with
    SIGINT ignored (a shell's background job: `pytest ... &`), which the child would inherit."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
