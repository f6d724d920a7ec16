"""Live meshcat view of a running simulation (`fwmav-swarm run SCENARIO --view`, env render_mode="human").

    view = LiveView(scenario, flowers, n_vehicles)        # starts a meshcat server on localhost
    print(view.url)                                       # open it in a browser
    view.update(t, swarm, task)                           # call as often as you like (throttled to max_fps)
    view.close()

Each update that is not throttled sends ONE meshcat message for all vehicles: a `set_animation`
whose single clip moves every vehicle (and its wings) from the previous to the current pose over the
wall-clock time between two updates (see `scene`). Flowers whose state changed are re-coloured (one
`set_object` each, only on a change) and, with `trails=True`, one line-segments object holding every
trail is re-sent once per `trail_period_s`. `batched=False` sends one `set_transform` per vehicle
and wing instead (3 N messages per update; kept to measure what batching saves).
"""
from __future__ import annotations

import time
import webbrowser

import numpy as np

from . import scene
from .server import MeshcatServer


class LiveView:
    def __init__(self, scenario, flowers, n_vehicles, *, zmq_url: str | None = None, open_browser: bool = False,
                 max_fps: float = 20.0, trails: bool = False, trail_points: int = 300, trail_period_s: float = 1.0,
                 temperature_colours: bool = False, batched: bool = True):
        if not (isinstance(n_vehicles, (int, np.integer)) and n_vehicles >= 1):
            raise ValueError(f"n_vehicles: expected a positive integer, got {n_vehicles!r}")
        if not max_fps > 0:
            raise ValueError(f"max_fps: expected a rate > 0 [1/s], got {max_fps!r}")
        self.scenario, self.flowers, self.n = scenario, flowers, int(n_vehicles)
        self.min_interval_s = 1.0 / float(max_fps)
        self.trails, self.trail_points, self.trail_period_s = bool(trails), int(trail_points), float(trail_period_s)
        self.temperature_colours, self.batched = bool(temperature_colours), bool(batched)
        self._closed = False
        self._server = MeshcatServer(zmq_url=zmq_url)
        self.stats = {"updates": 0, "sent_frames": 0, "messages": 0, "bytes": 0, "seconds": 0.0}
        self._last_wall = -np.inf
        self._last_trail = -np.inf
        self._prev: dict | None = None
        self._trail: list[np.ndarray] = []
        self._flower_state = np.zeros(flowers.n, np.int8)
        try:
            for c in scene.static_commands(scenario, flowers, self.n):
                self._send(c)
            if self.trails:
                self._send(scene.set_object(f"{scene.ROOT}/trails", scene.trail_object([])))
        except BaseException:
            self.close()
            raise
        if open_browser:
            webbrowser.open(self.url, new=2)

    @property
    def url(self) -> str:
        return self._server.web_url

    @property
    def zmq_url(self) -> str:
        return self._server.zmq_url

    def _send(self, cmd: dict) -> None:
        data = scene.pack(cmd)
        self._server.send(cmd, data)
        self.stats["messages"] += 1
        self.stats["bytes"] += len(data)

    def update(self, t: float, swarm, task=None) -> None:
        """One batched scene update from a Swarm (and a TaskModel); skipped (cheaply) when the last
        one was less than 1 / max_fps ago."""
        if self._closed:
            return
        self.stats["updates"] += 1
        now = time.perf_counter()
        if now - self._last_wall < self.min_interval_s:
            return
        t0 = now
        pose = {"pos": np.array(swarm.pos, float), "quat": np.array(swarm.quat, float),
                "theta": np.array(swarm.theta, float), "phi": np.array(swarm.phi, float)}
        if self.temperature_colours:
            pose["rgb"] = scene.temperature_rgb(np.max(swarm.T_case, axis=1))
        if self.batched:
            prev = self._prev or pose
            dt = float(np.clip(now - self._last_wall, 0.02, 0.5)) if self._prev is not None else 0.02
            times = np.array([0.0, dt])
            st = lambda k: np.stack([prev[k], pose[k]])   # noqa: E731
            tracks = scene.vehicle_tracks(times, st("pos"), st("quat"), times, st("theta"), st("phi"),
                                          body_rgb=st("rgb") if self.temperature_colours else None)
            self._send(scene.animation_command(tracks))
        else:
            self._send_transforms(pose)
        if task is not None and self.flowers.n:
            state = scene.flower_state(task.flower_pollinated, task.flower_received)
            for i in np.flatnonzero(state != self._flower_state):
                rgb = scene.flower_rgb(self.flowers.species[i], state[i])
                self._send(scene.set_object(f"{scene.ROOT}/flowers/{scene.flower_name(i)}/head",
                                            scene.flower_head(int(i), rgb, float(self.flowers.pos[i, 2]))))
            self._flower_state = state
        if self.trails:
            self._trail.append(pose["pos"].copy())
            if len(self._trail) > self.trail_points:
                del self._trail[0]
            if now - self._last_trail >= self.trail_period_s:
                P = np.stack(self._trail)                     # (K, N, 3)
                self._send(scene.set_object(f"{scene.ROOT}/trails", scene.trail_object([P[:, j] for j in range(self.n)])))
                self._last_trail = now
        self._prev = pose
        self._last_wall = now
        self.stats["sent_frames"] += 1
        self.stats["seconds"] += time.perf_counter() - t0

    def _send_transforms(self, pose: dict) -> None:
        from .scene import ROOT, set_transform, vehicle_name
        R = _rotation_matrices(pose["quat"])
        wl, wr = scene.wing_quats_xyzw(pose["theta"], pose["phi"])
        for j in range(self.n):
            v = vehicle_name(j)
            m = np.eye(4)
            m[:3, :3], m[:3, 3] = R[j], pose["pos"][j]
            self._send(set_transform(f"{ROOT}/vehicles/{v}", m))
            for side, q, sgn in (("wl", wl[j], 1.0), ("wr", wr[j], -1.0)):
                mw = np.eye(4)
                mw[:3, :3] = _rotation_matrices(np.array([[q[3], q[0], q[1], q[2]]]))[0]
                mw[:3, 3] = (scene.HINGE_M[0], sgn * scene.HINGE_M[1], scene.HINGE_M[2])
                self._send(set_transform(f"{ROOT}/vehicles/{v}/{v}_{side}", mw))

    def static_html(self) -> str:
        """meshcat's static export of the current scene (through the server)."""
        return self._server.static_html()

    def close(self) -> None:
        """Stops the meshcat server (if this view started it). Idempotent."""
        if self._closed:
            return
        self._closed = True
        self._server.close()

    def __enter__(self) -> "LiveView":
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


def _rotation_matrices(q_wxyz) -> np.ndarray:
    from ..swarm import rotation_matrices
    return rotation_matrices(np.asarray(q_wxyz, float))
