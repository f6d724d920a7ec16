"""The runner's engine chunks with and without the 230 Hz wing samples (recording.Recorder.next_wing_s):
engine calls per simulated second and wall time, alternating, 3 repetitions.

    python benchmarks/viz_wing_chunks.py N
"""
import math
import sys
import time

import numpy as np

from fwmav_swarm.scenario import load_scenario
from fwmav_swarm.task import build_swarm
N = int(sys.argv[1])
scn = load_scenario("pollination", {"swarm.n_vehicles": N, "swarm.placement.mode": "random"})
sw = build_swarm(scn, threads=1)
sw.set_drive(vpp=2.0, vb=2.5, freq=23.0)
dt, sub = scn.dt, scn.substeps
def pattern(wing_rate):
    ks = set()
    next_frame, next_w = 0.0, 0.0
    k = 0
    for p in range(23):
        end = (p + 1) * sub
        while k < end:
            if k * dt >= next_frame - 1e-12:
                next_frame += 1 / 120
            kn = min(end, max(k + 1, math.ceil(next_frame / dt - 1e-9)))
            if wing_rate:
                kn = min(kn, max(k + 1, math.ceil(next_w / dt - 1e-9)))
            k = kn
            if wing_rate and k * dt >= next_w - 1e-12:
                next_w = (math.floor(k * dt * wing_rate + 1e-6) + 1) / wing_rate
            ks.add(k)
    return sorted(ks)
for rep in range(3):
    for wr in (0, 10 / scn.control_dt):
        ks = pattern(wr)
        t0 = time.perf_counter(); k0 = 0
        th = []
        for k in ks:
            sw.step(k - k0); k0 = k
            if wr: th.append(np.array(sw.theta, np.float32))
        w = time.perf_counter() - t0
        print(f"N={N} wing_rate={wr:6.1f} Hz: {len(ks)} engine calls per simulated second, {w:.3f} s wall")
