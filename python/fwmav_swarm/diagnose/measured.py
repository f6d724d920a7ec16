"""Measured data: a table of time series from a bench or flight experiment (docs/measured-data.md).

A data set is a table `NAME.csv` (or `NAME.parquet`) with a metadata YAML `NAME.yaml` beside it:

    time [s],drive_vpp_left [V],drive_vb_left [V],drive_freq_left [Hz],current_left [mA],...
    0.000,2.77,2.5,23.0,0.0,...

Every column header names its unit in brackets (or, in Parquet, the field's `unit` metadata, or the
metadata YAML's `units:` mapping does). The
metadata names the experiment kind and the vehicle parameter file the data are compared against.
Only `time` and the commanded drive of at least one motor are required; every other channel may be
missing. Values are converted to SI on load (temperatures stay in °C, like the vehicle files).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..files import write_atomic
from ..units import to_si

FORMAT_VERSION = 1
EXPERIMENT_KINDS = ("bench", "proof_mass", "thermal", "hover")

# column -> (SI unit, description)
_SIDES = ("left", "right")
COLUMNS: dict[str, tuple[str, str]] = {"time": ("s", "time since the start of the record")}
for _s in _SIDES:
    COLUMNS.update({
        f"drive_vpp_{_s}": ("V", f"commanded driver input, peak-to-peak, {_s} motor (u = vpp/2 sin(2 pi f t + phase) + vb, 0-5 V)"),
        f"drive_vb_{_s}": ("V", f"commanded driver input offset, {_s} motor (2.5 V = zero voltage)"),
        f"drive_freq_{_s}": ("Hz", f"commanded drive frequency, {_s} motor"),
        f"drive_phase_{_s}": ("rad", f"commanded drive phase, {_s} motor (optional, 0 if absent)"),
        f"voltage_{_s}": ("V", f"motor terminal voltage, {_s}"),
        f"current_{_s}": ("A", f"motor current, {_s}"),
        f"theta_{_s}": ("rad", f"flap angle, {_s} wing (positive forward)"),
        f"phi_{_s}": ("rad", f"wing pitch angle, {_s} wing"),
        f"T_case_{_s}": ("degC", f"motor case temperature, {_s}"),
    })
for _a in "xyz":
    COLUMNS[f"force_{_a}"] = ("N", f"load-cell force, body {_a} (tared)")
for _a in "xyz":
    COLUMNS[f"torque_{_a}"] = ("N*m", f"load-cell torque about the CoM, body {_a} (tared)")
for _a in "xyz":
    COLUMNS[f"pos_{_a}"] = ("m", f"position of the body CoM, world {_a}")
for _a in ("roll", "pitch", "yaw"):
    COLUMNS[_a] = ("rad", f"body {_a} (Z-Y-X Euler angles, eq. 6.4)")

DRIVE_FIELDS = ("vpp", "vb", "freq", "phase")
INPUT_COLUMNS = tuple(f"drive_{f}_{s}" for s in _SIDES for f in DRIVE_FIELDS)
CHANNELS = tuple(c for c in COLUMNS if c != "time" and c not in INPUT_COLUMNS)

# extra unit spellings for measured channels (vehicle-file units are in units.py)
_EXTRA_UNITS = {"n*m": 1.0, "nm": 1.0, "mn*m": 1e-3, "n*mm": 1e-3, "mn*mm": 1e-6, "mv": 1e-3, "khz": 1e3}


class MeasuredDataError(ValueError):
    """A measured-data file is missing, malformed or holds a value of the wrong form."""


def _si_factor(unit: str, where: str) -> float:
    key = unit.strip().lower().replace(" ", "")
    if key in _EXTRA_UNITS:
        return _EXTRA_UNITS[key]
    try:
        return float(to_si(1.0, unit, where))
    except ValueError as e:
        raise MeasuredDataError(str(e)) from None


def _dimension(unit: str) -> str:
    """Coarse dimension of a unit string, to catch e.g. a current column given in volts."""
    key = unit.strip().lower().replace(" ", "")
    groups = {"s": {"s", "ms"}, "V": {"v", "mv"}, "A": {"a", "ma"}, "Hz": {"hz", "khz"}, "rad": {"rad", "deg"},
              "N": {"n", "mn"}, "N*m": {"n*m", "nm", "mn*m", "n*mm", "mn*mm"}, "degC": {"degc"},
              "m": {"m", "mm", "cm"}}
    for dim, keys in groups.items():
        if key in keys:
            return dim
    return "?"


@dataclass
class MeasuredData:
    """One experiment: SI columns (time [s] first) and its metadata.

    columns: name -> (n,) float array in SI (see COLUMNS); kind: experiment kind; vehicle: the
    vehicle file the data are compared against; meta: the rest of the metadata (free form);
    path: where the data were read from."""

    columns: dict[str, np.ndarray]
    kind: str
    vehicle: str = "baseline"
    meta: dict = field(default_factory=dict)
    path: str = ""

    @property
    def time(self) -> np.ndarray:
        return self.columns["time"]

    @property
    def channels(self) -> list[str]:
        """Measured output channels present (inputs and time excluded), in COLUMNS order."""
        return [c for c in CHANNELS if c in self.columns]

    def drive(self, side: str) -> dict[str, np.ndarray] | None:
        """Commanded drive of one motor, {vpp, vb, freq, phase} arrays, or None if not recorded."""
        if f"drive_vpp_{side}" not in self.columns:
            return None
        n = self.time.size
        return {f: self.columns.get(f"drive_{f}_{side}", np.zeros(n) if f != "vb" else np.full(n, 2.5))
                for f in DRIVE_FIELDS}


# ---------------------------------------------------------------------------- paths
TABLE_SUFFIXES = (".csv", ".parquet")


def _table_of(stem: Path, given: str | Path) -> Path:
    """STEM.csv or STEM.parquet, whichever exists (STEM.csv if neither; refused if both)."""
    found = [stem.with_name(stem.name + s) for s in TABLE_SUFFIXES if stem.with_name(stem.name + s).exists()]
    if len(found) > 1:
        raise MeasuredDataError(f"{given}: both {found[0].name} and {found[1].name} are there; name the table to use")
    return found[0] if found else stem.with_name(stem.name + ".csv")


def data_paths(path: str | Path) -> tuple[Path, Path]:
    """(table, yaml) for a data set given as a directory (holding data.csv or data.parquet), a .csv or
    .parquet table, or its .yaml metadata."""
    p = Path(path)
    if p.is_dir():
        p = _table_of(p / "data", path)
    elif p.suffix in (".yaml", ".yml"):
        return _table_of(p.with_suffix(""), path), p
    if p.suffix not in TABLE_SUFFIXES:
        raise MeasuredDataError(f"{path}: expected a directory with data.csv or data.parquet, a .csv or .parquet "
                                f"file, or its .yaml metadata")
    return p, p.with_suffix(".yaml")


# ---------------------------------------------------------------------------- reading
def _parse_header(cells: list[str], units_meta: dict, csv_path: Path,
                  field_units: list[str | None] | None = None) -> list[tuple[str, float]]:
    """[(column name, factor to SI)] of a header; field_units: units stored with the columns (Parquet)."""
    out, seen = [], set()
    for j, cell in enumerate(cells):
        raw = cell.strip()
        name, unit = raw, None
        if raw.endswith("]") and "[" in raw:
            name, unit = raw[:raw.index("[")].strip(), raw[raw.index("[") + 1:-1].strip()
        if unit is None and field_units is not None:
            unit = field_units[j]
        where = f"{csv_path}: header, column {j + 1} ({raw!r})"
        if name not in COLUMNS:
            raise MeasuredDataError(f"{where}: unknown column {name!r}; known columns: {', '.join(COLUMNS)} "
                                    f"(see docs/measured-data.md)")
        if name in seen:
            raise MeasuredDataError(f"{where}: column {name!r} appears twice")
        seen.add(name)
        if unit is None:
            unit = units_meta.get(name)
        if unit is None:
            raise MeasuredDataError(f"{where}: no unit for {name!r}; write it in the header as "
                                    f"'{name} [{COLUMNS[name][0]}]' or under 'units:' in the metadata")
        si = COLUMNS[name][0]
        if _dimension(str(unit)) != _dimension(si):
            raise MeasuredDataError(f"{where}: unit {unit!r} does not fit {name!r}, expected a unit of {si}")
        out.append((name, _si_factor(str(unit), where)))
    if "time" not in seen:
        raise MeasuredDataError(f"{csv_path}: no 'time' column; the first column should be 'time [s]'")
    if not any(f"drive_vpp_{s}" in seen for s in _SIDES):
        raise MeasuredDataError(f"{csv_path}: no commanded drive (drive_vpp_left / drive_vpp_right); the model "
                                f"needs the recorded inputs to simulate the experiment")
    return out


def read_meta(yaml_path: Path) -> dict:
    if not yaml_path.exists():
        raise MeasuredDataError(f"{yaml_path}: metadata file not found; every CSV needs a YAML beside it "
                                f"naming at least 'experiment: {{kind: ...}}' and 'vehicle:'")
    try:
        meta = yaml.safe_load(yaml_path.read_text())
    except yaml.YAMLError as e:
        raise MeasuredDataError(f"{yaml_path}: not valid YAML: {e}") from None
    if not isinstance(meta, dict):
        raise MeasuredDataError(f"{yaml_path}: expected a mapping at the top level")
    exp = meta.get("experiment")
    if not isinstance(exp, dict) or exp.get("kind") not in EXPERIMENT_KINDS:
        raise MeasuredDataError(f"{yaml_path}: experiment.kind: expected one of {', '.join(EXPERIMENT_KINDS)}, "
                                f"got {exp.get('kind') if isinstance(exp, dict) else exp!r}")
    if not isinstance(meta.get("vehicle", "baseline"), str):
        raise MeasuredDataError(f"{yaml_path}: vehicle: expected a vehicle name or path to a YAML file")
    units = meta.get("units", {}) or {}
    if not isinstance(units, dict):
        raise MeasuredDataError(f"{yaml_path}: units: expected a mapping column -> unit")
    for key in ("supply_voltage",):
        if key in exp and not (isinstance(exp[key], (int, float)) and exp[key] > 0):
            raise MeasuredDataError(f"{yaml_path}: experiment.{key}: expected a positive number [V], got {exp[key]!r}")
    return meta


def _csv_table(csv_path: Path, meta: dict) -> tuple[list[tuple[str, float]], np.ndarray]:
    """Header (name, SI factor) and values (rows, columns) of a CSV file; empty cells are NaN."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(row for row in f if row.strip() and not row.startswith("#")))
    if len(rows) < 3:
        raise MeasuredDataError(f"{csv_path}: expected a header and at least 2 rows of data")
    cols = _parse_header(rows[0], meta.get("units", {}) or {}, csv_path)
    vals = np.empty((len(rows) - 1, len(cols)))
    for i, row in enumerate(rows[1:]):
        if len(row) != len(cols):
            raise MeasuredDataError(f"{csv_path}: data row {i + 1}: {len(row)} cells, the header has {len(cols)}")
        for j, cell in enumerate(row):
            try:
                vals[i, j] = float(cell)
            except ValueError:
                if cell.strip() != "":
                    raise MeasuredDataError(f"{csv_path}: data row {i + 1}, column {cols[j][0]!r}: "
                                            f"{cell!r} is not a number") from None
                vals[i, j] = math.nan
    return cols, vals


def _parquet_table(pq_path: Path, meta: dict) -> tuple[list[tuple[str, float]], np.ndarray]:
    """Header and values of a Parquet file: numeric columns, nulls read as missing (NaN); a column's
    unit is in its name ('current_left [mA]'), its field metadata (key 'unit') or the YAML's units:."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - pyarrow is a dependency
        raise MeasuredDataError(f"{pq_path}: reading Parquet needs pyarrow (pip install pyarrow)") from None
    try:
        table = pq.read_table(pq_path)
    except (pa.ArrowException, OSError) as e:
        raise MeasuredDataError(f"{pq_path}: not a readable Parquet file: {e}") from None
    if table.num_rows < 2:
        raise MeasuredDataError(f"{pq_path}: expected at least 2 rows of data, found {table.num_rows}")
    units = [(f.metadata or {}).get(b"unit", b"").decode() or None for f in table.schema]
    cols = _parse_header(table.column_names, meta.get("units", {}) or {}, pq_path, units)
    vals = np.empty((table.num_rows, len(cols)))
    for j, (f, (name, _)) in enumerate(zip(table.schema, cols)):
        if not (pa.types.is_floating(f.type) or pa.types.is_integer(f.type)):
            raise MeasuredDataError(f"{pq_path}: column {name!r}: type {f.type} is not numeric; expected float64")
        vals[:, j] = table.column(j).to_numpy(zero_copy_only=False).astype(float)  # nulls -> NaN
    return cols, vals


def read(path: str | Path) -> MeasuredData:
    """Reads and validates a data set; raises MeasuredDataError naming the file, column and row."""
    table_path, yaml_path = data_paths(path)
    meta = read_meta(yaml_path)
    if not table_path.exists():
        raise MeasuredDataError(f"{table_path}: data file not found (metadata {yaml_path} is there)")
    load = _parquet_table if table_path.suffix == ".parquet" else _csv_table
    cols, vals = load(table_path, meta)
    for j, (name, _) in enumerate(cols):
        bad = np.nonzero(np.isinf(vals[:, j]) | (np.isnan(vals[:, j]) & (name in ("time",) + INPUT_COLUMNS)))[0]
        if bad.size:
            x = vals[bad[0], j]
            raise MeasuredDataError(f"{table_path}: data row {bad[0] + 1}, column {name!r}: "
                                    f"{'empty' if math.isnan(x) else f'{x:g}'} is not a finite number (only measured "
                                    f"channels may have empty cells)")
    columns = {name: vals[:, j] * fac for j, (name, fac) in enumerate(cols)}
    t = columns["time"]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        raise MeasuredDataError(f"{table_path}: data row {bad[0] + 2}, column 'time': time must increase strictly "
                                f"({t[bad[0]]:g} s then {t[bad[0] + 1]:g} s)")
    for side in _SIDES:
        for fld, lo, hi in (("vpp", 0.0, 10.0), ("vb", 0.0, 5.0), ("freq", 0.0, 200.0)):
            c = f"drive_{fld}_{side}"
            if c in columns:
                out = np.nonzero((columns[c] < lo) | (columns[c] > hi))[0]
                if out.size:
                    raise MeasuredDataError(f"{table_path}: data row {out[0] + 1}, column {c!r}: {columns[c][out[0]]:g} "
                                            f"outside [{lo:g}, {hi:g}] {COLUMNS[c][0]}")
    return MeasuredData(columns=columns, kind=meta["experiment"]["kind"], vehicle=meta.get("vehicle", "baseline"),
                        meta=meta, path=str(table_path))


# ---------------------------------------------------------------------------- writing
def write(data: MeasuredData, directory: str | Path, stem: str = "data", fmt: str = "csv") -> Path:
    """Writes DIR/STEM.csv or DIR/STEM.parquet (SI units in the column names) and DIR/STEM.yaml;
    returns the table's path."""
    if fmt not in ("csv", "parquet"):
        raise MeasuredDataError(f"format: expected csv or parquet, got {fmt!r}")
    d = Path(directory)
    names = ["time"] + [c for c in COLUMNS if c != "time" and c in data.columns]
    for c in data.columns:
        if c not in COLUMNS:
            raise MeasuredDataError(f"column {c!r}: unknown; known columns: {', '.join(COLUMNS)}")
    n = data.time.size
    arr = np.stack([np.asarray(data.columns[c], float).reshape(n) for c in names], 1)
    headers = [f"{c} [{COLUMNS[c][0]}]" for c in names]
    if fmt == "csv":
        lines = [",".join(headers)]
        lines += [",".join("" if math.isnan(x) else f"{x:.9g}" for x in row) for row in arr]
        table_bytes = ("\n".join(lines) + "\n").encode()
    else:
        import io

        import pyarrow as pa
        import pyarrow.parquet as pq
        fields = [pa.field(h, pa.float64(), metadata={"unit": COLUMNS[c][0]}) for h, c in zip(headers, names)]
        tab = pa.Table.from_arrays([pa.array(arr[:, j]) for j in range(len(names))], schema=pa.schema(fields))
        buf = io.BytesIO()
        pq.write_table(tab, buf)
        table_bytes = buf.getvalue()
    meta = dict(data.meta)
    meta["format_version"] = FORMAT_VERSION
    meta.setdefault("experiment", {})["kind"] = data.kind
    meta["vehicle"] = data.vehicle
    other = d / f"{stem}{'.parquet' if fmt == 'csv' else '.csv'}"
    if other.exists():  # a directory holds one table: the reader refuses two
        other.unlink()
    write_atomic(d / f"{stem}.{fmt}", table_bytes)
    write_atomic(d / f"{stem}.yaml", yaml.safe_dump(meta, sort_keys=False))
    return d / f"{stem}.{fmt}"
