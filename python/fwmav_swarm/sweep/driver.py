"""Runs a sweep on Ray: one task per run, bounded retries, resume, progress, table and plot.

    from fwmav_swarm.sweep import load_sweep, run_sweep
    result = run_sweep(load_sweep("my_sweep.yaml"), out_dir="sweeps/my_sweep")   # local Ray
    result = run_sweep(sweep, out_dir, address="ray://head:10001")                 # an existing cluster

Connection: an already initialised Ray (`ray.init(...)` by the caller) is used as it is (address must
then be None); otherwise
`address` joins a cluster, and without it a local Ray instance is started on this machine's cores
(and shut down at the end). Each run is a task reserving `threads` CPUs (`set: {simulation.threads}`,
default 1); at most `max_parallel` runs are in flight (default: as many as the cluster's CPUs hold).

Failures: an exception in the run or a crashed worker is retried by the driver up to `retries`
times (so every attempt and its error is known), then recorded as failed with its last error
(`reason` "error"). A run still going `timeout_s` wall-clock seconds after it was submitted is
stopped (its worker killed: ray.cancel force) and recorded as failed at once with `reason` "timeout"
(not retried: a run that hangs or is too slow would do so again); the sweep goes on.
Resume: finished runs already recorded in out_dir (same run id = same parameters and seed, same base
scenario) are skipped; failed ones are tried again. With `keep_outputs`, a run directory holding a
checkpoint of the same scenario (a run stopped by a timeout or an interrupted sweep) is continued
from it (`fwmav-swarm run --resume`) rather than started over.
"""
from __future__ import annotations

import os
import sys
import time
import traceback
from collections import deque
from dataclasses import dataclass
from pathlib import Path

from .records import load_records, write_json_atomic, write_record
from .results import format_results, plot, write_table
from .spec import Sweep, SweepFileError
from .task import execute

INSTALL_HINT = ("fwmav-swarm sweep needs Ray and pyarrow, the optional extra `distributed`: "
                "pip install 'fwmav-swarm[distributed]' (from a source tree: pip install '.[distributed]')")


class MissingDependency(RuntimeError):
    pass


class RayConnectionError(RuntimeError):
    """--address names no reachable Ray head node."""


def check_address(address: str, timeout_s: float = 5.0) -> None:
    """For a HOST:PORT address (not `auto`, not `ray://`), fails fast when nothing listens there;
    ray.init itself would keep retrying for minutes."""
    import socket

    if "://" in address or address in ("auto", "local"):
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise RayConnectionError(f"--address {address!r}: expected HOST:PORT (the head node's GCS port, "
                                 f"6379 by default), ray://HOST:PORT or auto")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as e:
        raise RayConnectionError(f"--address {address}: no Ray head node reachable there ({e}); start one with "
                                 f"`ray start --head` or give the address it printed") from None


def require_ray():
    """Imports ray (and pyarrow); raises MissingDependency with the install command."""
    try:
        import pyarrow  # noqa: F401
        import ray
    except ImportError as e:
        raise MissingDependency(f"{INSTALL_HINT} ({e})") from None
    return ray


@dataclass
class SweepResult:
    out_dir: Path
    records: list              # one per run of the sweep, in sweep order (finished or failed)
    ran: int                   # runs executed this time (finished or failed)
    skipped: int               # finished before (resumed)
    attempts: int              # task submissions this time, retries included
    table: Path
    plot: Path | None
    wall_seconds: float

    @property
    def finished(self) -> int:
        return sum(r["status"] == "finished" for r in self.records)

    @property
    def failed(self) -> int:
        return sum(r["status"] == "failed" for r in self.records)


def _error_text(exc: BaseException) -> tuple[str, str]:
    """(one-line error, full text) of a failed attempt; a task's own exception is unwrapped."""
    cause = getattr(exc, "cause", None)
    inner = cause if isinstance(cause, BaseException) else exc
    short = f"{type(inner).__name__}: {inner}".strip().splitlines()
    full = str(exc) if inner is not exc else "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return (short[0] if short else type(inner).__name__)[:500], full[-8000:]


def _connect(ray, address: str | None, log) -> bool:
    """Connects to Ray; True when this call started (and so must stop) it."""
    if ray.is_initialized():
        if address:
            raise RayConnectionError(f"address={address!r}: Ray is already initialised in this process; call "
                                     f"ray.shutdown() first, or leave address=None to use that instance")
        return False
    kw = dict(include_dashboard=False, log_to_driver=False, configure_logging=True, logging_level="warning")
    if address:
        check_address(address)
        log(f"joining the Ray cluster at {address} ...")
        ray.init(address=address, **kw)
    else:
        n = os.cpu_count() or 1
        log(f"starting a local Ray instance on {n} CPU(s) (use --address to join a cluster) ...")
        ray.init(address="local", num_cpus=n, **kw)
    return True


def _write_meta(out: Path, sweep: Sweep, n_runs: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "sweep.json", {"name": sweep.name, "sweep_file": str(sweep.source_path),
                                           "base_scenario": sweep.base_path, "fingerprint": sweep.fingerprint,
                                           "varied": sweep.varied, "seeds": list(sweep.seeds),
                                           "runs": n_runs, "metrics": list(sweep.metrics)})


def run_work(scenario) -> float:
    """Estimated cost of one run for the sweep's progress and ETA [vehicle-seconds simulated]: the
    engine's work grows with vehicles x simulated time (docs/performance.md); runs that end early
    (task.end_when_done) make the ETA an upper bound."""
    return float(scenario.swarm.n_vehicles) * float(scenario.simulation.duration_s)


def run_sweep(sweep: Sweep, out_dir: str | Path | None = None, address: str | None = None,
              max_parallel: int | None = None, progress: bool = True, run_fn=None, log=None) -> SweepResult:
    """Runs every run of the sweep not finished before into out_dir; see the module docstring.

    run_fn(scenario, run_dir) -> summary dict replaces the default `task.run_scenario` (it must be
    picklable by Ray: tests use it to inject failures). Raises MissingDependency without Ray,
    SweepFileError when out_dir holds runs of another base scenario, KeyboardInterrupt when
    interrupted (after stopping the runs in flight; the finished ones stay recorded)."""
    ray = require_ray()
    say = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    out = Path(out_dir) if out_dir is not None else Path("sweeps") / sweep.name
    if out.exists() and not out.is_dir():
        raise SweepFileError(str(out), [("", "the output directory exists and is not a directory")])
    if max_parallel is not None and (not isinstance(max_parallel, int) or max_parallel < 1):
        raise ValueError(f"max_parallel must be an integer >= 1, got {max_parallel!r}")
    points = sweep.points()
    old = load_records(out)
    other = [r for r in old.values() if r.get("fingerprint") != sweep.fingerprint]
    if other:
        raise SweepFileError(str(out), [("", f"holds {len(other)} run(s) of a different base scenario or `set:` "
                                             f"overrides than {sweep.source_path}; use another --out DIR, or "
                                             f"delete {out / 'runs'} to start over")])
    done = {p.run_id: old[p.run_id] for p in points if old.get(p.run_id, {}).get("status") == "finished"}
    pending = [p for p in points if p.run_id not in done]
    t0 = time.perf_counter()
    started = False
    new: dict[str, dict] = {}
    submitted = 0
    bar = None
    inflight: dict = {}
    try:
        if pending:
            started = _connect(ray, address, say)
            cpus = float(ray.cluster_resources().get("CPU", 0))
            if sweep.threads > cpus:
                raise SweepFileError(sweep.source_path, [("set.simulation.threads", (
                    f"each run reserves {sweep.threads} CPU(s), the Ray cluster has {cpus:g}; lower it"))])
        _write_meta(out, sweep, len(points))
        if pending:
            k = max_parallel or max(1, int(cpus // sweep.threads))
            say(f"sweep {sweep.name}: {len(points)} run(s), {len(done)} finished before (skipped), "
                f"{len(pending)} to run, up to {k} at a time, {sweep.threads} CPU(s) each, "
                f"retries {sweep.retries}"
                + (f", timeout {sweep.timeout_s:g} s per run" if sweep.timeout_s is not None else "") + f"; output {out}")
            remote = ray.remote(num_cpus=sweep.threads, max_retries=0, retry_exceptions=False)(execute)
            # progress and ETA by estimated work, not by run count: a run costs about its vehicles x
            # simulated seconds, so the 8-vehicle runs that come last do not make the ETA too short
            work = {p.run_id: run_work(p.scenario) for p in points}
            scale = 100.0 / max(sum(work.values()), 1e-12)
            if progress:
                from ..progress import progress_bar
                bar = progress_bar(100.0, initial=scale * sum(work[r] for r in done), unit="% of the work",
                                   desc=sweep.name, file=sys.stderr, dynamic_ncols=True,
                                   bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} % of the work "
                                              "[{elapsed}<{remaining}{postfix}]")
            queue = deque((p, 1, []) for p in pending)
            n_fail = 0

            def status():
                if bar is not None:
                    fin = len(done) + sum(r["status"] == "finished" for r in new.values())
                    bar.set_postfix_str(f"finished {fin}, failed {n_fail}, remaining {len(points) - fin - n_fail}",
                                        refresh=False)

            status()
            while queue or inflight:
                while queue and len(inflight) < k:
                    p, attempt, errors = queue.popleft()
                    run_dir = str((out / "runs" / p.run_id).resolve()) if sweep.keep_outputs else None
                    inflight[remote.remote(p.scenario, run_dir, run_fn)] = (p, attempt, errors, time.monotonic())
                    submitted += 1
                wait_s = None
                if sweep.timeout_s is not None:
                    first_deadline = min(t + sweep.timeout_s for *_, t in inflight.values())
                    wait_s = max(0.05, first_deadline - time.monotonic())
                ready, _ = ray.wait(list(inflight), num_returns=1, timeout=wait_s)
                if not ready and sweep.timeout_s is not None:
                    now = time.monotonic()
                    for ref in [r for r, (*_, t) in inflight.items() if now - t >= sweep.timeout_s]:
                        p, attempt, errors, t = inflight.pop(ref)
                        try:
                            ray.cancel(ref, force=True)     # kills the worker: the run stops now
                        except Exception:  # noqa: BLE001  (already finished or gone: nothing to stop)
                            pass
                        short = f"timeout: still running {now - t:.0f} s after it started (timeout_s {sweep.timeout_s:g} s)"
                        rec = {"run_id": p.run_id, "parameters": p.parameters, "seed": p.seed,
                               "fingerprint": sweep.fingerprint, "attempts": attempt, "status": "failed",
                               "reason": "timeout", "error": short, "errors": errors + [short], "traceback": None,
                               "wall_seconds": now - t, "node": None, "summary": None}
                        n_fail += 1
                        say(f"run {p.run_id} {p.parameters} seed {p.seed} failed: {short}")
                        write_record(out, rec)
                        new[p.run_id] = rec
                        status()
                        if bar is not None:
                            bar.update(1)
                for ref in ready:
                    p, attempt, errors, _t = inflight.pop(ref)
                    rec = {"run_id": p.run_id, "parameters": p.parameters, "seed": p.seed,
                           "fingerprint": sweep.fingerprint, "attempts": attempt}
                    try:
                        res = ray.get(ref)
                    except Exception as e:  # the run raised, or its worker died
                        short, full = _error_text(e)
                        errors = errors + [short]
                        if attempt <= sweep.retries:
                            queue.append((p, attempt + 1, errors))
                            continue
                        rec.update(status="failed", reason="error", error=short, errors=errors, traceback=full,
                                   wall_seconds=None, node=None, summary=None)
                        n_fail += 1
                        say(f"run {p.run_id} {p.parameters} seed {p.seed} failed after {attempt} attempt(s): {short}")
                    else:
                        rec.update(status="finished", reason=None, error=None, errors=errors, wall_seconds=res["wall_seconds"],
                                   node=res["node"], summary=res["summary"])
                    write_record(out, rec)
                    new[p.run_id] = rec
                    status()
                    if bar is not None:
                        bar.update(scale * work[p.run_id])   # finished or failed for good: done either way
    except KeyboardInterrupt:
        # Runs in flight are not force-cancelled: Ray 2.61 aborts the driver (exit 1, "Tried to complete
        # task that was not pending") when a force-cancel meets a run whose reply is already on its way.
        # When this call started or joined Ray, ray.shutdown() below ends this driver's job and Ray stops
        # its workers, the runs in flight with them. In the caller's own Ray instance they are cancelled
        # cooperatively (KeyboardInterrupt in the task) and that instance stays up.
        if not started:
            for ref in list(inflight):
                try:
                    ray.cancel(ref)
                except Exception:  # noqa: BLE001  (already finished or gone: nothing to stop)
                    pass
        if bar is not None:
            bar.close()
            bar = None
        say(f"interrupted: {len(done) + len(new)} run(s) recorded in {out / 'runs'}; run the same command "
            f"again to resume (finished runs are skipped)")
        raise
    finally:
        if bar is not None:
            bar.close()
        if started:
            ray.shutdown()
    records = [new.get(p.run_id) or done.get(p.run_id) for p in points]
    records = [r for r in records if r is not None]
    table = write_table(records, sweep.varied, out / "results.parquet")
    png = plot(records, sweep.varied, list(sweep.metrics), sweep.plot_x, out / "sweep.png",
               title=sweep.name)
    return SweepResult(out, records, ran=len(new), skipped=len(done), attempts=submitted, table=table,
                       plot=png, wall_seconds=time.perf_counter() - t0)


def summary_text(sweep: Sweep, result: SweepResult) -> str:
    lines = [f"sweep {sweep.name}: {result.finished} finished, {result.failed} failed of {len(result.records)} "
             f"run(s) ({result.ran} run now with {result.attempts} attempt(s), {result.skipped} finished before) "
             f"in {result.wall_seconds:.1f} s",
             format_results(result.records, sweep.varied, list(sweep.metrics))]
    for r in result.records:
        if r["status"] == "failed":
            lines.append(f"FAILED {r['run_id']} {r['parameters']} seed {r['seed']} after {r['attempts']} "
                         f"attempt(s): {r['error']}")
    lines.append(f"table: {result.table}")
    lines.append(f"plot:  {result.plot}" if result.plot else "plot:  (none: no finished run or nothing varied)")
    return "\n".join(lines)
