"""Cost of the live view per frame: time in LiveView.update (the simulation's thread) and in the
sender thread (building the one set_animation message, the meshcat server's acknowledgement),
for several swarm sizes, no browser connected.

    python benchmarks/viz_live.py [--n 20,100,1000] [--frames 20]
"""
from __future__ import annotations

import argparse
import sys
import time

from fwmav_swarm.pollination.scenario import load_scenario
from fwmav_swarm.swarm import Swarm
from fwmav_swarm.pollination.task import TaskModel, generate_flowers, initial_positions
from fwmav_swarm.viz import LiveView


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", default="20,100,1000")
    p.add_argument("--frames", type=int, default=20)
    a = p.parse_args(argv)
    print(f"{'N':>6} {'update() ms':>12} {'sender ms':>10} {'kB/frame':>9} {'max frames/s':>13}")
    for n in (int(x) for x in a.n.split(",")):
        scn = load_scenario("pollination", {"swarm.n_vehicles": n, "swarm.placement.mode": "random"})
        flowers = generate_flowers(scn)
        sw = Swarm(scn.load_vehicle(), n=n, mode="bench", dt=scn.dt, threads=1)
        sw.reset(positions=initial_positions(scn, 0.5))
        task = TaskModel.from_scenario(scn, flowers)
        with LiveView(scn, flowers, n, max_fps=1e6, temperature_colours=True) as view:
            view.update(0.0, sw, task)
            view.flush()
            s0 = dict(view.stats)
            t0 = time.perf_counter()
            for k in range(a.frames):
                sw.step(5)
                view.update(0.01 * (k + 1), sw, task)
                view.flush()
            wall = time.perf_counter() - t0
            s = view.stats
            upd = (s["seconds"] - s0["seconds"]) / a.frames * 1e3
            snd = (s["sender_seconds"] - s0["sender_seconds"]) / a.frames * 1e3
            kb = (s["bytes"] - s0["bytes"]) / a.frames / 1e3
            print(f"{n:>6} {upd:12.3f} {snd:10.2f} {kb:9.1f} {a.frames / wall:13.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
