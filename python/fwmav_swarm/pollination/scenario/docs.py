"""docs/scenarios.md's key table, generated from the schema (`python -m fwmav_swarm.pollination.scenario`)."""
from __future__ import annotations

import dataclasses
import typing

import yaml

from .schema import Scenario, to_plain
from .validator import range_text, type_hints, type_name


def schema_rows(cls=Scenario, prefix: str = "") -> list[tuple[str, str, str, str, str, str]]:
    """(key, type, unit, default, allowed, description) for every key, depth first (docs/scenarios.md)."""
    rows = []
    hints = type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.metadata.get("internal"):
            continue
        key = f"{prefix}{f.name}"
        tp = hints[f.name]
        md = f.metadata
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        default = f.default if f.default is not dataclasses.MISSING else (f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        if dataclasses.is_dataclass(tp):
            rows.append((key, "mapping", "", "", "", md.get("doc", "")))
            rows += schema_rows(tp, key + ".")
            continue
        if origin is tuple and args and dataclasses.is_dataclass(args[0]):
            n = len(default) if default else 0
            rows.append((key, "list of mappings", "", f"{n} item(s)" if n else "[]", "", md.get("doc", "")))
            rows += schema_rows(args[0], key + "[].")
            continue
        dflt = yaml.safe_dump(to_plain(default), default_flow_style=True).strip().removesuffix("...").strip()
        rows.append((key, type_name(tp), md.get("unit", "-"), dflt, range_text(md), md.get("doc", "")))
    return rows


def schema_markdown() -> str:
    out = ["| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
    esc = lambda x: str(x).replace("|", "\\|")  # noqa: E731
    for k, t, u, d, a, doc in schema_rows():
        dd = f"`{esc(d)}`" if d else ""
        out.append(f"| `{k}` | {esc(t)} | {esc(u)} | {dd} | {esc(a)} | {esc(doc)} |")
    return "\n".join(out)


