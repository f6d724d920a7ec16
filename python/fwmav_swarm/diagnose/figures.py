"""Summary figures: measured numbers (not time series) with their units, uncertainties, sources,
provenance and the conditions needed to simulate them (docs/measured-data.md, "Summary figures").

    from fwmav_swarm.diagnose.figures import load_figures
    figs = load_figures("thesis")            # the shipped set, data/measured/thesis/figures.yaml
    figs["hover_current"].value              # 0.24 (unit "A")

A set is found by name like a shipped vehicle: a path to a YAML file, a directory holding
`figures.yaml`, or the name of a folder under `fwmav_swarm/data/measured/`.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

MEASURED_DIR = Path(__file__).resolve().parent.parent / "data" / "measured"
FIGURES_FILE = "figures.yaml"
PROVENANCES = ("flight-measured", "bench-measured", "model-derived")
UNCERTAINTY_SOURCES = ("printed", "estimated")
REQUIRED = ("name", "value", "unit", "uncertainty", "uncertainty_source", "source", "provenance", "conditions")
OPTIONAL = ("uncertainty_reason", "notes", "printed_value", "printed_uncertainty", "printed_unit")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


class FiguresFileError(ValueError):
    """A summary-figures file is missing, malformed, or holds an invalid figure."""


@dataclass(frozen=True)
class Figure:
    name: str
    value: float
    unit: str
    uncertainty: float
    uncertainty_source: str           # "printed" | "estimated"
    source: str                       # table / figure / section of the thesis
    provenance: str                   # one of PROVENANCES
    conditions: dict[str, Any] = field(default_factory=dict)
    uncertainty_reason: str = ""
    notes: str = ""
    printed_value: float | None = None
    printed_uncertainty: float | None = None
    printed_unit: str = ""

    @property
    def scorable(self) -> bool:
        """True for measurements; model-derived figures are for comparison only, never for scoring."""
        return self.provenance != "model-derived"


@dataclass
class FigureSet:
    name: str
    path: Path
    description: str
    source: str
    figures: list[Figure]

    def __getitem__(self, name: str) -> Figure:
        for f in self.figures:
            if f.name == name:
                return f
        raise KeyError(f"{self.path}: no figure named {name!r}")

    def __iter__(self):
        return iter(self.figures)

    def __len__(self) -> int:
        return len(self.figures)

    def names(self) -> list[str]:
        return [f.name for f in self.figures]

    def by_provenance(self, provenance: str) -> list[Figure]:
        if provenance not in PROVENANCES:
            raise ValueError(f"unknown provenance {provenance!r}; expected one of {', '.join(PROVENANCES)}")
        return [f for f in self.figures if f.provenance == provenance]


def shipped_sets() -> list[str]:
    return sorted(p.parent.name for p in MEASURED_DIR.glob(f"*/{FIGURES_FILE}"))


def resolve_figures_path(path_or_name: str | Path) -> Path:
    p = Path(path_or_name)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    if p.is_dir() and (p / FIGURES_FILE).is_file():
        return p / FIGURES_FILE
    cand = MEASURED_DIR / str(path_or_name) / FIGURES_FILE
    if re.fullmatch(r"[A-Za-z0-9_\-]+", str(path_or_name)) and cand.is_file():
        return cand
    raise FiguresFileError(f"summary figures {str(path_or_name)!r} not found; give a YAML file, a directory holding "
                           f"{FIGURES_FILE}, or one of the shipped sets: {', '.join(shipped_sets()) or '(none)'}")


def _number(path: Path, fig: str, key: str, x: Any, positive: bool = False) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise FiguresFileError(f"{path}: figure {fig!r}, key {key!r}: expected a number, got {x!r}")
    x = float(x)
    if not math.isfinite(x):
        raise FiguresFileError(f"{path}: figure {fig!r}, key {key!r}: expected a finite number, got {x!r}")
    if positive and not x > 0:
        raise FiguresFileError(f"{path}: figure {fig!r}, key {key!r}: must be > 0, got {x!r}")
    return x


def _text(path: Path, fig: str, key: str, x: Any) -> str:
    if not isinstance(x, str) or not x.strip():
        raise FiguresFileError(f"{path}: figure {fig!r}, key {key!r}: expected a non-empty string, got {x!r}")
    return x.strip()


def _figure(path: Path, i: int, d: Any) -> Figure:
    if not isinstance(d, dict):
        raise FiguresFileError(f"{path}: figures[{i}]: expected a mapping, got {d!r}")
    raw_name = d.get("name")
    fig = raw_name if isinstance(raw_name, str) and raw_name else f"figures[{i}]"
    for k in REQUIRED:
        if k not in d:
            raise FiguresFileError(f"{path}: figure {fig!r}, key {k!r}: missing (required: {', '.join(REQUIRED)})")
    unknown = set(d) - set(REQUIRED) - set(OPTIONAL)
    if unknown:
        raise FiguresFileError(f"{path}: figure {fig!r}, key {sorted(unknown)[0]!r}: unknown key; known keys: "
                               f"{', '.join(REQUIRED + OPTIONAL)}")
    name = _text(path, fig, "name", d["name"])
    if not _NAME.match(name):
        raise FiguresFileError(f"{path}: figure {fig!r}, key 'name': expected snake_case (a-z, 0-9, _), got {name!r}")
    prov = d["provenance"]
    if prov not in PROVENANCES:
        raise FiguresFileError(f"{path}: figure {name!r}, key 'provenance': expected one of "
                               f"{', '.join(PROVENANCES)}, got {prov!r}")
    usrc = d["uncertainty_source"]
    if usrc not in UNCERTAINTY_SOURCES:
        raise FiguresFileError(f"{path}: figure {name!r}, key 'uncertainty_source': expected one of "
                               f"{', '.join(UNCERTAINTY_SOURCES)}, got {usrc!r}")
    reason = ""
    if usrc == "estimated":
        if "uncertainty_reason" not in d:
            raise FiguresFileError(f"{path}: figure {name!r}, key 'uncertainty_reason': missing (required when "
                                   f"uncertainty_source is 'estimated')")
        reason = _text(path, name, "uncertainty_reason", d["uncertainty_reason"])
    cond = d["conditions"]
    if cond is None:
        cond = {}
    if not isinstance(cond, dict) or not all(isinstance(k, str) for k in cond):
        raise FiguresFileError(f"{path}: figure {name!r}, key 'conditions': expected a mapping of named conditions, "
                               f"got {cond!r}")
    notes = d.get("notes", "")
    if notes and not isinstance(notes, str):
        raise FiguresFileError(f"{path}: figure {name!r}, key 'notes': expected a string, got {notes!r}")
    pv = d.get("printed_value")
    pu = d.get("printed_uncertainty")
    return Figure(
        name=name,
        value=_number(path, name, "value", d["value"]),
        unit=_text(path, name, "unit", d["unit"]),
        uncertainty=_number(path, name, "uncertainty", d["uncertainty"], positive=True),
        uncertainty_source=usrc,
        source=_text(path, name, "source", d["source"]),
        provenance=prov,
        conditions=dict(cond),
        uncertainty_reason=reason,
        notes=notes.strip() if notes else "",
        printed_value=None if pv is None else _number(path, name, "printed_value", pv),
        printed_uncertainty=None if pu is None else _number(path, name, "printed_uncertainty", pu, positive=True),
        printed_unit=_text(path, name, "printed_unit", d["printed_unit"]) if "printed_unit" in d else "",
    )


def load_figures(path_or_name: str | Path = "thesis") -> FigureSet:
    """Load and validate a summary-figures file (a path, a directory or a shipped set's name)."""
    path = resolve_figures_path(path_or_name)
    try:
        with open(path) as f:
            raw = yaml.safe_load(f)
    except yaml.YAMLError as e:
        raise FiguresFileError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(raw, dict):
        raise FiguresFileError(f"{path}: expected a mapping with a 'figures' list")
    if raw.get("format_version") != 1:
        raise FiguresFileError(f"{path}: format_version: expected 1, got {raw.get('format_version')!r}")
    items = raw.get("figures")
    if not isinstance(items, list) or not items:
        raise FiguresFileError(f"{path}: figures: expected a non-empty list of figures")
    figs, seen = [], set()
    for i, d in enumerate(items):
        fig = _figure(path, i, d)
        if fig.name in seen:
            raise FiguresFileError(f"{path}: figure {fig.name!r}, key 'name': duplicate name")
        seen.add(fig.name)
        figs.append(fig)
    return FigureSet(name=str(raw.get("name", path.parent.name)), path=path,
                     description=str(raw.get("description", "")), source=str(raw.get("source", "")), figures=figs)
