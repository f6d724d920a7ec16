"""The generic validator: converts raw YAML values to the schema's types, checking ranges, choices
and patterns, and collects every error with its dotted key path (nothing is returned unless all pass)."""
from __future__ import annotations

import dataclasses
import math
import re
import types
import typing

import numpy as np
import yaml

from .schema import IDENT, FreeForm


class OverrideStr(str):
    """A string that came from an override: parsed as YAML when the key is not a string."""


# written out as the plain string it is (a scenario's source_text dumps its raw mapping, overrides
# included: a sweep setting swarm.vehicle to a file or a name must not fail on the marker type)
yaml.SafeDumper.add_representer(OverrideStr, lambda dumper, s: dumper.represent_str(str(s)))


class Ctx:
    def __init__(self):
        self.errors: list[tuple[str, str]] = []

    def err(self, key: str, msg: str) -> None:
        self.errors.append((key, msg))


BAD = object()
_HINTS: dict[type, dict] = {}


def type_hints(cls) -> dict:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def type_name(tp) -> str:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is FreeForm:
        return "mapping of name -> number | bool | string | list of numbers"
    if dataclasses.is_dataclass(tp):
        return "mapping"
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        return " | ".join(type_name(a) for a in inner) + " | null"
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {type_name(args[0])}"
        return f"list of {len(args)} {type_name(args[0])}"
    return {bool: "true | false", int: "integer", float: "number", str: "string"}.get(tp, str(tp))


def range_text(md: dict) -> str:
    lo, hi = md.get("lo"), md.get("hi")
    if md.get("choices"):
        return "one of " + ", ".join(map(str, md["choices"]))
    if lo is None and hi is None:
        return ""
    lb = "(" if md.get("lo_open") else "["
    fmt = lambda x: f"{x:g}" if isinstance(x, float) else str(x)  # noqa: E731
    return f"{lb}{fmt(lo)}, {fmt(hi)}]"


def check_range(x, md: dict, key: str, ctx: Ctx) -> bool:
    lo, hi = md.get("lo"), md.get("hi")
    if lo is not None and (x < lo or (md.get("lo_open") and x == lo)):
        ctx.err(key, f"{x!r} is out of range; allowed: {range_text(md)}")
        return False
    if hi is not None and x > hi:
        ctx.err(key, f"{x!r} is out of range; allowed: {range_text(md)}")
        return False
    return True


def convert(tp, value, key: str, md: dict, ctx: Ctx):
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if isinstance(value, OverrideStr) and tp is not str and not (origin in (typing.Union, types.UnionType) and str in args):
        try:
            value = yaml.safe_load(str(value))
        except yaml.YAMLError:
            pass
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        if value is None:
            return None
        return convert(inner[0], value, key, md, ctx)
    if dataclasses.is_dataclass(tp):
        return build(tp, value, key, ctx)
    if tp is FreeForm:
        return free_form(value, key, ctx)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            ctx.err(key, f"expected {type_name(tp)}, got {show(value)}")
            return BAD
        if not (len(args) == 2 and args[1] is Ellipsis) and len(value) != len(args):
            ctx.err(key, f"expected {type_name(tp)}, got {len(value)} item(s)")
            return BAD
        elem = args[0]
        out = [convert(elem, v, f"{key}.{i}", md, ctx) for i, v in enumerate(value)]
        return BAD if any(o is BAD for o in out) else tuple(out)
    if tp is bool:
        if not isinstance(value, bool):
            ctx.err(key, f"expected true | false, got {show(value)}")
            return BAD
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (isinstance(value, float) and value.is_integer()):
            ctx.err(key, f"expected an integer, got {show(value)}" + (f"; allowed: {range_text(md)}" if range_text(md) else ""))
            return BAD
        value = int(value)
        return value if check_range(value, md, key, ctx) else BAD
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            ctx.err(key, f"expected a number, got {show(value)}" + (f"; allowed: {range_text(md)}" if range_text(md) else ""))
            return BAD
        value = float(value)
        if not math.isfinite(value):
            ctx.err(key, f"expected a finite number, got {value!r}")
            return BAD
        return value if check_range(value, md, key, ctx) else BAD
    if tp is str:
        if not isinstance(value, str):
            ctx.err(key, f"expected a string, got {show(value)}")
            return BAD
        value = str(value)
        if md.get("choices") and value not in md["choices"]:
            ctx.err(key, f"{value!r} is not allowed; allowed: {range_text(md)}")
            return BAD
        if md.get("pattern") and not re.match(md["pattern"], value):
            ctx.err(key, f"{value!r} is not a valid name (letters, digits, _ and -, starting with a letter or _)")
            return BAD
        return value
    raise TypeError(f"unsupported schema type {tp} at {key}")  # pragma: no cover


def show(v) -> str:
    s = repr(v)
    return f"{type(v).__name__} {s if len(s) < 60 else s[:57] + '...'}"


def free_form(value, key: str, ctx: Ctx):
    if value is None:
        return {}
    if not isinstance(value, dict):
        ctx.err(key, f"expected a mapping of name -> value, got {show(value)}")
        return BAD
    out, ok = {}, True
    for k, v in value.items():
        kk = f"{key}.{k}"
        if isinstance(v, OverrideStr):
            try:
                v = yaml.safe_load(str(v))
            except yaml.YAMLError:
                v = str(v)
        if not isinstance(k, str) or not IDENT.match(k):
            ctx.err(kk, "names must be identifiers (letters, digits, _)")
            ok = False
        elif isinstance(v, bool) or isinstance(v, str):
            out[k] = v
        elif isinstance(v, (int, float)):
            if not math.isfinite(v):
                ctx.err(kk, f"expected a finite number, got {v!r}")
                ok = False
            else:
                out[k] = v
        elif isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
            out[k] = list(v)
        else:
            ctx.err(kk, f"expected a number, true | false, a string or a non-empty list of finite numbers, got {show(v)}")
            ok = False
    return out if ok else BAD


def build(cls, raw, key: str, ctx: Ctx):
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        ctx.err(key or "(top level)", f"expected a mapping, got {show(raw)}")
        return cls()
    fields = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
    for k in raw:
        if k not in fields:
            ctx.err(f"{key}.{k}" if key else str(k), f"unknown key; allowed in {key or 'the top level'}: {', '.join(fields)}")
    hints = type_hints(cls)
    kw = {}
    for name, f in fields.items():
        if name not in raw:
            continue
        v = convert(hints[name], raw[name], f"{key}.{name}" if key else name, f.metadata, ctx)
        if v is not BAD:
            kw[name] = v
    return cls(**kw)


