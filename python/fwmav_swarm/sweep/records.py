"""The sweep's output directory: one JSON record per run (the resume state), written atomically.

    DIR/runs/<run_id>.json   {run_id, status: finished | failed, reason (failed: error | timeout),
                              parameters, seed, attempts, errors, error, wall_seconds, node,
                              fingerprint, summary}
    DIR/runs/<run_id>/       the run's own outputs, only with keep_outputs: true

A record exists only once its run has finished or has failed for good, so whatever was interrupted
leaves nothing behind and is simply run again; `finished` records are skipped on a re-run.
"""
from __future__ import annotations

import json
from pathlib import Path
from .. import files


def runs_dir(out_dir: Path) -> Path:
    return Path(out_dir) / "runs"


def write_json_atomic(path: Path, data) -> None:
    files.write_json_atomic(path, data, allow_nan=False, default=str)


def write_record(out_dir: Path, record: dict) -> None:
    write_json_atomic(runs_dir(out_dir) / f"{record['run_id']}.json", record)


def load_records(out_dir: Path) -> dict[str, dict]:
    """run_id -> record of every readable record in DIR/runs (unreadable ones are ignored: re-run)."""
    out = {}
    d = runs_dir(out_dir)
    if not d.is_dir():
        return out
    for p in sorted(d.glob("*.json")):
        try:
            r = json.loads(p.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(r, dict) and r.get("run_id") == p.stem and r.get("status") in ("finished", "failed"):
            out[p.stem] = r
    return out
