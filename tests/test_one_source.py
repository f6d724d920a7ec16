"""The engine's interface has one source, the C++ tables in cpp/include/fwmav/fields.hpp (issue 12).

Python reads the parameter fields, the state layout, the enums (Mode, WingModel, DriveMode, Effect)
and the event bits from the compiled module; these tests fail if Python declares any of them by
hand, or if the C++ defaults and the shipped default vehicle disagree.
"""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import fwmav_swarm as fs
from fwmav_swarm import _engine, effects, engine_params, reference, swarm
from fwmav_swarm.engine_params import to_engine_params

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "fwmav_swarm"


# ------------------------------------------------------------------ C++ defaults = shipped vehicle
# VehicleParams fields the Python layer derives from the vehicle file (rigid-body data of the body
# and the wing plate, blade-element strips, damper plates, ground contact points, the motor
# friction from the unloaded currents) or sets per vehicle (effect switches): the C++ default is
# zero / empty / all effects off for these, not the default vehicle's value. Every other field
# must be equal to the last bit.
DERIVED_FIELDS = {
    "body_mass", "body_com", "body_inertia",              # engine_params.body_rigid
    "n_strips", "strip_r", "strip_chord", "strip_dr",     # vehicle.wing_geometry
    "wing_mass", "wing_com", "wing_inertia",              # vehicle.wing_geometry
    "pitch_inertia",                                      # plate + added air about the pitch axis
    "b_m",                                                # engine_params.motor_friction
    "n_damper_plates", "damper_center", "damper_normal", "damper_area",  # engine_params.damper_plates
    "n_contacts", "contact_points",                       # engine_params.contact_points
}


def test_cpp_defaults_equal_the_default_vehicle():
    built = to_engine_params(fs.Vehicle.load("thesis_3g2"))
    default = _engine.VehicleParams()
    assert set(_engine.PARAM_FIELDS) >= DERIVED_FIELDS
    differ = []
    for name in _engine.PARAM_FIELDS:
        if name in DERIVED_FIELDS:
            continue
        a, b = getattr(built, name), getattr(default, name)
        if not (list(a) == list(b) if isinstance(a, (list, tuple)) else a == b):
            differ.append(f"{name}: default vehicle {a!r}, C++ default {b!r}")
    assert not differ, "C++ defaults (cpp/include/fwmav/fields.hpp) differ from thesis_3g2.yaml:\n" + "\n".join(differ)


def test_param_fields_export_describes_every_accessor():
    fields = _engine.PARAM_FIELDS
    default = _engine.VehicleParams()
    accessors = {k for k in dir(default) if not k.startswith("_")} - {"effects_on", "effects_p0", "effects_p1"}
    assert set(fields) == accessors
    for name, f in fields.items():
        assert f["unit"] and f["doc"], name
        assert f["type"] in ("int", "double", "int[2]", "double[2]", "double[3]", "double[6]", "list[double]")
        value = getattr(default, name)
        assert (list(value) == list(f["default"])) if isinstance(value, list) else value == f["default"]


# ------------------------------------------------------------------ exports and their consumers
def test_state_layout_is_contiguous_and_matches_the_engine_views():
    layout = _engine.STATE_LAYOUT
    off = 0
    for name, (o, w) in layout.items():  # in state-vector order
        assert o == off, name
        off += w
    assert off == _engine.N_STATE == reference.N_STATE
    e = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=3)._e
    for name, (o, w) in layout.items():
        v = getattr(e, name)
        assert v.shape == ((3,) if w == 1 else (3, w)), name
        assert name in _engine.STATE_UNITS
    # the reference's slot offsets are the engine's
    for const, slot in (("POS", "pos"), ("QUAT", "quat"), ("VEL", "vel"), ("OMEGA", "omega"), ("THETA", "theta"),
                        ("PHI", "phi"), ("THETA_DOT", "theta_dot"), ("PHI_DOT", "phi_dot"), ("TW", "T_w"),
                        ("TC", "T_c"), ("OMEGA_EFF", "omega_eff"), ("DRIVE_PHASE", "drive_phase"),
                        ("HEAVE", "heave"), ("HEAVE_DOT", "heave_dot")):
        assert getattr(reference, const) == layout[slot][0]


def test_enums_are_the_python_names():
    assert engine_params.MODES == {"free": 0, "bench": 1, "prescribed": 2}
    assert engine_params.WING_MODELS == {"plate": 0, "proof_mass": 1}
    assert {k: int(v) for k, v in _engine.DriveMode.__members__.items()} == {"sine": 0, "volts": 1, "current_loop": 2}
    assert swarm.DriveMode is _engine.DriveMode
    assert swarm.EVENT_BITS == _engine.EVENT_BITS == reference.EVENT_BITS


def test_effect_indices_come_from_the_engine():
    engine = {k: int(v) for k, v in _engine.Effect.__members__.items()}
    assert [e.name for e in effects.EFFECTS] == list(engine)
    for e in effects.EFFECTS:
        assert e.index == engine[e.name]
    assert len(effects.EFFECTS) == _engine.N_EFFECTS == len(_engine.VehicleParams().effects_on)
    for const, name in (("E_WINDING_TEMP", "winding_temp_coeff"), ("E_BUSHING_HEAT", "bushing_friction_heat"),
                        ("E_SPEED_CONV", "speed_dependent_convection"), ("E_SPRING_ASYM", "spring_asymmetry"),
                        ("E_SPRING_LIMIT", "spring_deflection_limit"), ("E_GEAR_WEAR", "gearbox_wear"),
                        ("E_HEAVE", "stroke_plane_compliance"), ("E_TWIST", "twist_lift_factor"),
                        ("E_WAKE", "wake_capture"), ("E_REBOUND", "stopper_rebound")):
        assert getattr(reference, const) == engine[name]


def test_effect_switch_reaches_the_engine_by_name():
    """Switching an effect on by its Python name sets the engine's slot of the same name."""
    v = fs.Vehicle.load("baseline")
    for e in effects.EFFECTS:
        w = v.copy()
        w.set_effect(e.name, True)
        P = to_engine_params(w)
        on = [k for k, idx in _engine.Effect.__members__.items() if P.effects_on[int(idx)]]
        assert on == [e.name]


def test_drive_modes_reach_the_engine():
    s = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=2, mode="bench")
    s.set_drive(vpp=1.0, current_loop=[True, False])
    assert list(s._raw) == [int(_engine.DriveMode.current_loop), int(_engine.DriveMode.sine)]
    s.set_voltage(1.0)
    assert list(s._raw) == [int(_engine.DriveMode.volts)] * 2
    with pytest.raises(ValueError, match="drive mode"):
        s._e.set_drive_all(np.array([3, 0], dtype=np.int32), s._vpp, s._vb, s._freq, s._phase, s._vraw, s._wind)
    x = np.zeros(_engine.N_STATE)
    x[_engine.STATE_LAYOUT["quat"][0]] = 1.0
    a = _engine.derivative(s.params(0), {"raw": _engine.DriveMode.volts, "v_raw": [1.0, 1.0]}, 0.0, x, np.zeros(2))
    b = _engine.derivative(s.params(0), {"raw": 1, "v_raw": [1.0, 1.0]}, 0.0, x, np.zeros(2))
    assert np.array_equal(a[0], b[0]) and a[1]["voltage"] == [1.0, 1.0]


# ------------------------------------------------------------------ no hand copies in the package
KNOWN_HAND_COPIES: set[tuple[str, str]] = set()   # (file name, source line) of a tolerated hand copy: none


def _engine_names() -> dict[str, set[str]]:
    return {
        "enum": (set(_engine.Mode.__members__) | set(_engine.WingModel.__members__)
                 | set(_engine.DriveMode.__members__) | set(_engine.Effect.__members__)),
        "slot": set(_engine.STATE_LAYOUT) | set(_engine.SNAP_FIELDS),
        "event": set(_engine.EVENT_BITS),
        "param": set(_engine.PARAM_FIELDS),
    }


def _is_int(node) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        node = node.operand
    return isinstance(node, ast.Constant) and type(node.value) is int


def _ints(node) -> bool:
    """An int literal, or a tuple/list of them."""
    if isinstance(node, (ast.Tuple, ast.List)):
        return bool(node.elts) and all(_ints(e) for e in node.elts)
    return _is_int(node)


def _ident(node) -> str | None:
    """The trailing identifier of a name, attribute or subscripted name/attribute (None for a
    mapping looked up by a string key: raw["count"] is a YAML entry, not a drive code)."""
    while isinstance(node, ast.Subscript):
        if isinstance(node.slice, ast.Constant) and isinstance(node.slice.value, str):
            return None
        node = node.value
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def _constant_names(names: dict[str, set[str]]) -> set[str]:
    """Upper-case names a module would give a hand-copied engine constant."""
    out = {"N_STATE", "N_EFFECTS", "MAX_STRIPS", "SNAP_WIDTH"}
    for n in names["enum"] | names["slot"]:
        out |= {n.upper(), n.upper().replace("_", "")}
    return out


def hand_copies(path: Path, names: dict[str, set[str]]) -> list[tuple[int, str]]:
    """(line, reason) of every engine constant declared by hand in one source file."""
    tree = ast.parse(path.read_text(), str(path))
    consts = _constant_names(names)
    known_keys = names["enum"] | names["slot"] | names["event"]
    drive_like = {"raw", "_raw", "mode", "drive_mode", "wing_model"}
    effect_arrays = {"effects_on", "effects_p0", "effects_p1", "eon", "ep0", "ep1"}
    found: list[tuple[int, str]] = []

    def targets(t):
        if isinstance(t, (ast.Tuple, ast.List)):
            for e in t.elts:
                yield from targets(e)
        else:
            yield t

    for node in ast.walk(tree):
        # {"free": 0, "bench": 1}, {"pos": (0, 3)}, {"diverged": 1, ...}
        if isinstance(node, ast.Dict) and len(node.keys) >= 2 and all(
                isinstance(k, ast.Constant) and isinstance(k.value, str) for k in node.keys):
            if {k.value for k in node.keys} <= known_keys and all(_ints(v) for v in node.values):
                found.append((node.lineno, "dict of engine names to literal codes/offsets"))
        # ["rho", "g", "T_amb", ...]: a hand-kept list of parameter fields
        if isinstance(node, (ast.List, ast.Tuple, ast.Set)) and len(node.elts) >= 4 and all(
                isinstance(e, ast.Constant) and isinstance(e.value, str) for e in node.elts):
            if {e.value for e in node.elts} <= names["param"]:
                found.append((node.lineno, "literal list of engine parameter fields"))
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            tgts = node.targets if isinstance(node, ast.Assign) else [node.target]
            value = node.value
            if value is None:
                continue
            flat = [t for tt in tgts for t in targets(tt)]
            values = value.elts if isinstance(value, (ast.Tuple, ast.List)) and len(flat) > 1 else [value] * len(flat)
            for t, v in zip(flat, values):
                ident = _ident(t)
                if ident is None:
                    continue
                # FREE, BENCH = 0, 1 / THETA = 13 / E_GEAR_WEAR = 5 / N_STATE = 33
                if isinstance(t, ast.Name) and _ints(v) and (ident in consts or ident.startswith("E_")):
                    found.append((node.lineno, f"{ident} bound to a literal engine constant"))
                # p.mode = 1 / self._raw[:] = 2 / raw = np.where(cl, 2, 0)
                if ident in drive_like and not isinstance(t, ast.Name):
                    lit = _ints(v) or (isinstance(v, ast.Call) and _ident(v.func) in ("where", "full", "full_like")
                                       and any(_ints(a) for a in v.args[1:]))
                    if lit:
                        found.append((node.lineno, f"{ident} set to a literal code"))
        # raw == 2, p.mode != 0
        if isinstance(node, ast.Compare) and all(isinstance(op, (ast.Eq, ast.NotEq)) for op in node.ops):
            sides = [node.left, *node.comparators]
            if any(_ident(s) in drive_like for s in sides) and any(_is_int(s) for s in sides):
                found.append((node.lineno, "comparison of a mode/drive code with a literal"))
        # eon[:, 4], p.effects_on[3]
        if isinstance(node, ast.Subscript) and _ident(node.value) in effect_arrays:
            sl = node.slice
            parts = sl.elts if isinstance(sl, ast.Tuple) else [sl]
            if any(_is_int(p) for p in parts):
                found.append((node.lineno, "literal effect index"))
        # EffectSpec("name", 4, ...) / EffectSpec(..., index=4)
        if isinstance(node, ast.Call) and _ident(node.func) == "EffectSpec":
            if (len(node.args) > 1 and _is_int(node.args[1])) or any(k.arg == "index" for k in node.keywords):
                found.append((node.lineno, "effect index declared by hand"))
    return found


def test_no_engine_constant_is_declared_by_hand_in_python():
    names = _engine_names()
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 20, PACKAGE
    bad, seen_known = [], set()
    for f in files:
        lines = f.read_text().splitlines()
        for line, why in hand_copies(f, names):
            src = lines[line - 1].strip()
            if (f.name, src) in KNOWN_HAND_COPIES:
                seen_known.add((f.name, src))
                continue
            bad.append(f"{f.relative_to(PACKAGE)}:{line}: {why}: {src}")
    assert not bad, ("engine interface declared by hand in Python; read it from fwmav_swarm._engine "
                     "(PARAM_FIELDS, STATE_LAYOUT, Mode, WingModel, DriveMode, Effect, EVENT_BITS):\n" + "\n".join(bad))
    assert seen_known == KNOWN_HAND_COPIES, f"fixed, remove from KNOWN_HAND_COPIES: {KNOWN_HAND_COPIES - seen_known}"


@pytest.mark.parametrize("snippet", [
    'MODES = {"free": 0, "bench": 1, "prescribed": 2}',
    "POS, QUAT, VEL = 0, 3, 7",
    "THETA_DOT = 17",
    "E_GEAR_WEAR = 5",
    "N_STATE = 33",
    "self._raw[:] = np.where(self._current_loop, 2, 0)",
    "p.mode = 1",
    "cl = self.raw == 2",
    "on = eon[:, 4]",
    'x = EffectSpec("gearbox_wear", 5, "d", ())',
    'scalars = ["rho", "g", "T_amb", "K_w", "R0"]',
    'LAYOUT = {"pos": (0, 3), "quat": (3, 4)}',
])
def test_the_scan_catches_hand_copies(tmp_path, snippet):
    f = tmp_path / "m.py"
    f.write_text(snippet + "\n")
    assert hand_copies(f, _engine_names()), snippet


def test_the_scan_passes_reads_from_the_engine(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("MODES = {n: int(v) for n, v in _engine.Mode.__members__.items()}\n"
                 "POS = _engine.STATE_LAYOUT['pos'][0]\n"
                 "self._raw[:] = np.where(cl, int(DriveMode.current_loop), int(DriveMode.sine))\n"
                 "if pl.mode == 'grid': pass\n"
                 "k = x[:, 2]\n")
    assert hand_copies(f, _engine_names()) == []
