"""What a checkpoint of `fwmav-swarm run` costs (issue 16): the engine state and one recording segment.

    python benchmarks/bench_checkpoint.py [--seconds 30]

For the shipped `pollination` (20 vehicles, 10 Hz frames, 230 Hz wing samples) and `large_field`
(240 vehicles, 2 Hz frames, no wing samples) scenarios: `Swarm.get_state()` pickled (the engine's
share of checkpoint.pkl; the controllers, sensors, task and allocator add arrays of the same order
per vehicle), and `Recorder.segment()` of `--seconds` of simulated frames (the file written, fsynced
and renamed; the frames repeat one state, so gzip makes the file smaller than a real run's). Compare
the times with the wall time of `--seconds` simulated: the run's real-time factor (docs/performance.md).
"""
from __future__ import annotations

import argparse
import pickle
import tempfile
import time
from pathlib import Path

from fwmav_swarm import Swarm, Vehicle
from fwmav_swarm.pollination.recording import Recorder
from fwmav_swarm.pollination.scenario import load_scenario
from fwmav_swarm.pollination.task import generate_flowers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per segment (simulation.checkpoint_s)")
    a = ap.parse_args()
    for name in ("pollination", "large_field"):
        scn = load_scenario(name)
        n = scn.swarm.n_vehicles
        s = Swarm(Vehicle.load(), n=n, variation_seed=1)
        t = time.perf_counter()
        b = pickle.dumps(s.get_state(), protocol=5)
        t_state = time.perf_counter() - t
        with tempfile.TemporaryDirectory() as d:
            rec = Recorder(Path(d) / "recording.h5", scn, generate_flowers(scn), n_vehicles=n)
            period = scn.record_every * scn.control_dt
            nfr, nw = int(a.seconds / period), int(a.seconds * rec.wing_rate_hz)
            for i in range(nfr):
                rec.record(i * period, s)
            for i in range(nw):
                rec.sample_wing_angles(i / rec.wing_rate_hz, s.theta, s.phi)
            t = time.perf_counter()
            p = rec.segment()
            t_seg = time.perf_counter() - t
            size = p.stat().st_size
            rec.close()
        print(f"{name}: {n} vehicles: engine state {len(b) / 1e6:.2f} MB pickled in {t_state * 1e3:.0f} ms; "
              f"segment of {a.seconds:g} s ({nfr} frames, {nw} wing samples) {size / 1e6:.2f} MB in {t_seg * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
