"""The package's layering: no import cycles between its modules and no private name imported across
sub-packages (docs/architecture.md). Read from the source with `ast`, so it needs no build."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "python" / "fwmav_swarm"
ROOT = "fwmav_swarm"
ALLOWED_PRIVATE = {"fwmav_swarm._engine"}  # the compiled engine is the package's own core module


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PKG.rglob("*.py")}


def _resolve(mod: str, is_pkg: bool, level: int, target: str | None) -> str:
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _imports(mods: dict[str, Path]):
    """(importer, imported module, imported name or None, line) for every import of the package's own
    modules, at module level or inside functions (a lazy import is still a dependency)."""
    out = []
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    target = _resolve(mod, is_pkg, node.level, node.module)
                elif node.module and (node.module == ROOT or node.module.startswith(ROOT + ".")):
                    target = node.module
                else:
                    continue
                for a in node.names:
                    sub = f"{target}.{a.name}"
                    if sub in mods or sub in ALLOWED_PRIVATE:   # `from . import module`
                        out.append((mod, sub, None, node.lineno))
                    else:
                        out.append((mod, target, a.name, node.lineno))
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name == ROOT or a.name.startswith(ROOT + "."):
                        out.append((mod, a.name, None, node.lineno))
    return out


def _graph(mods):
    g: dict[str, set[str]] = {m: set() for m in mods}
    for src, dst, _, _ in _imports(mods):
        # importing a.b.c runs a/__init__ and a/b/__init__ first: a package's __init__ is a dependency
        # only through what it imports itself, so count the module actually named
        if dst in mods and dst != src:
            g[src].add(dst)
    return g


def _cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def _is_init_reexport(src: str, dst: str, mods) -> bool:
    """A package's __init__ importing from its own sub-modules (its public face) is not a cycle edge
    that matters: the sub-module does not run the __init__ it came from."""
    return mods[src].name == "__init__.py" and dst.startswith(src + ".")


def test_the_package_has_modules():
    mods = _modules()
    assert {"fwmav_swarm.swarm", "fwmav_swarm.pollination.run", "fwmav_swarm.checks.thesis",
            "fwmav_swarm.control.pid", "fwmav_swarm.diagnose.workflow"} <= set(mods)


def test_no_import_cycles():
    mods = _modules()
    g = _graph(mods)
    for src in g:
        g[src] = {d for d in g[src] if not _is_init_reexport(src, d, mods) and mods[d].name != "__init__.py"}
    cycles = _cycles(g)
    assert not cycles, "import cycles between modules: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def _subpackage(mod: str) -> str:
    parts = mod.split(".")
    return ".".join(parts[:2]) if len(parts) > 2 else ROOT


def test_no_private_name_imported_across_packages():
    mods = _modules()
    bad = []
    for src, dst, name, line in _imports(mods):
        private = (name is not None and name.startswith("_") and not name.endswith("__")) or (
            name is None and dst.rsplit(".", 1)[-1].startswith("_") and not dst.endswith("__init__"))
        if not private or dst in ALLOWED_PRIVATE:
            continue
        owner = dst if name is not None else dst.rsplit(".", 1)[0]
        if _subpackage(owner if owner in mods and mods[owner].name != "__init__.py" else owner + ".x") != _subpackage(src):
            bad.append(f"{src}:{line} imports {dst}{'.' + name if name else ''}")
    assert not bad, "private names imported across sub-packages:\n" + "\n".join(bad)


@pytest.mark.parametrize("src, expected", [("fwmav_swarm.envs.pollination", "fwmav_swarm.envs"),
                                           ("fwmav_swarm.swarm", "fwmav_swarm")])
def test_subpackage_of_a_module(src, expected):
    assert _subpackage(src) == expected
