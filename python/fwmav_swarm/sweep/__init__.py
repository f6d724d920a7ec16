"""Parameter sweeps on Ray: `fwmav-swarm sweep SWEEP.yaml` (docs/sweeps.md).

    from fwmav_swarm.sweep import load_sweep, run_sweep
    sweep = load_sweep("scenarios/sweeps/heatsink_vs_swarm_size.yaml")   # validates every run
    result = run_sweep(sweep, out_dir="sweeps/heatsink", max_parallel=2)  # Ray tasks, resume, retries
    result.table, result.plot, result.finished, result.failed

`spec` reads and validates sweep files, `task` is what a Ray task runs, `driver` schedules the
tasks (retries, resume, progress), `records` keeps the per-run state in the output directory and
`results` writes the Parquet table and the plot. Ray and pyarrow are the optional extra
`distributed`, imported only when a sweep runs.
"""
from .driver import MissingDependency, RayConnectionError, SweepResult, run_sweep, summary_text
from .spec import Point, Sweep, SweepFileError, load_sweep, run_key, sweep_from_dict

__all__ = ["Point", "Sweep", "SweepFileError", "load_sweep", "run_key", "sweep_from_dict", "run_sweep",
           "SweepResult", "MissingDependency", "RayConnectionError", "summary_text"]
