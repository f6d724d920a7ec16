"""python/fwmav_swarm/_engine.pyi (the editor's view of the compiled engine) is current.

The stub is generated from the compiled module; after changing the bindings or the tables in
cpp/include/fwmav/fields.hpp, rebuild and regenerate it:

    pip install pybind11-stubgen
    pybind11-stubgen fwmav_swarm._engine -o python --numpy-array-wrap-with-annotated
"""
from __future__ import annotations

import ast
from pathlib import Path

from fwmav_swarm import _engine

STUB = Path(__file__).resolve().parents[1] / "python" / "fwmav_swarm" / "_engine.pyi"
REGENERATE = "regenerate: pybind11-stubgen fwmav_swarm._engine -o python --numpy-array-wrap-with-annotated"


def _stub():
    tree = ast.parse(STUB.read_text(), str(STUB))
    top, classes = {}, {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for b in node.body:
                if isinstance(b, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    members.add(b.name)
                elif isinstance(b, ast.AnnAssign) and isinstance(b.target, ast.Name):
                    members.add(b.target.id)
            classes[node.name] = members
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            top[node.name] = None
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top[node.target.id] = node.value
    return top, classes


def test_stub_and_marker_ship_with_the_package():
    assert STUB.is_file()
    assert (STUB.parent / "py.typed").is_file()


def test_stub_declares_every_public_name_of_the_engine():
    top, classes = _stub()
    public = {k for k in dir(_engine) if not k.startswith("_")}
    missing = public - set(top) - set(classes)
    assert not missing, f"{STUB.name} lacks {sorted(missing)}; {REGENERATE}"
    for cls in ("VehicleParams", "Engine", "Mode", "WingModel", "DriveMode", "Effect"):
        members = {k for k in dir(getattr(_engine, cls)) if not k.startswith("_")}
        assert not members - classes[cls], f"{cls}: {sorted(members - classes[cls])} not in the stub; {REGENERATE}"
        assert not {m for m in classes[cls] if not m.startswith("_")} - members, f"{cls}: stale members; {REGENERATE}"


def test_stub_constants_equal_the_engine_exports():
    top, _ = _stub()
    for name in ("N_STATE", "N_EFFECTS", "MAX_STRIPS", "SNAP_WIDTH", "SNAP_FIELDS", "EVENT_BITS", "STATE_LAYOUT",
                 "STATE_UNITS", "PARAM_FIELDS"):
        node = top.get(name)
        assert node is not None, f"{name} not in the stub; {REGENERATE}"
        value = eval(compile(ast.Expression(node), str(STUB), "eval"), {"__builtins__": {}}, {"list": list})
        assert value == getattr(_engine, name), f"{name} in the stub differs from the engine; {REGENERATE}"
