"""What one Ray task does: run one scenario (`pollination.run.prepare` + `pollination.run.run`) and return its summary.json.

Runs in a Ray worker process, possibly on another machine: it gets the validated Scenario (pickled),
runs it quietly (no progress bar; the run's printout is kept and returned), and hands back the
summary.json the run wrote. Outputs go to a temporary directory that is removed afterwards, unless
the sweep keeps them (`keep_outputs: true`, then `run_dir` must be reachable from the worker).
"""
from __future__ import annotations

import contextlib
import io
import json
import platform
import shutil
import tempfile
import time
from pathlib import Path


def run_scenario(scenario, run_dir: Path) -> dict:
    """Runs one validated scenario into run_dir and returns the summary.json it wrote. A run_dir
    holding a checkpoint of this same scenario (kept outputs of a run stopped by its timeout, a
    killed worker or an interrupted sweep) is continued from it (as `fwmav-swarm run --resume`);
    a checkpoint of anything else there is removed first (the sweep's own directory)."""
    from ..pollination.checkpoint import CHECKPOINT_FILE, SCENARIO_FILE, ResumeError, scenario_text
    from ..pollination.run import prepare, prepare_resume, run

    d = Path(run_dir)
    job = None
    if (d / CHECKPOINT_FILE).is_file():
        try:
            same = (d / SCENARIO_FILE).read_text() == scenario_text(scenario)
        except OSError:
            same = False
        if same:
            try:
                job = prepare_resume(d, progress=False)
            except ResumeError:
                job = None
        if job is None:
            (d / CHECKPOINT_FILE).unlink()
    if job is None:
        job = prepare(scenario, out_dir=run_dir, progress=False)
    job.log = lambda msg: None
    run(job)
    return json.loads((d / "summary.json").read_text())


def execute(scenario, run_dir: str | None, run_fn=None) -> dict:
    """Ray task body: {summary, wall_seconds, node, log}. Exceptions propagate (the driver retries)."""
    fn = run_fn or run_scenario
    t0 = time.perf_counter()
    tmp = None
    if run_dir is None:
        tmp = tempfile.mkdtemp(prefix="fwmav-sweep-run-")
        out = Path(tmp) / "run"
    else:
        out = Path(run_dir)
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            summary = fn(scenario, out)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    if tmp is not None:
        summary["out_dir"] = None   # the temporary run directory is gone
    return {"summary": summary, "wall_seconds": time.perf_counter() - t0, "node": platform.node(),
            "log": buf.getvalue()[-4000:]}
