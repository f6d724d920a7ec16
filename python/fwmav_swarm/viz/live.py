"""Live meshcat view of a running simulation (`fwmav-swarm run SCENARIO --view`, env render_mode="human").

    view = LiveView(scenario, flowers, n_vehicles)        # starts a meshcat server on localhost
    print(view.url)                                       # open it in a browser
    view.update(t, swarm, task)                           # call as often as you like (throttled to max_fps)
    view.close()

`update` only copies the state (positions, attitudes, wing angles, case temperatures, flower states)
into a one-frame slot; a sender thread turns it into meshcat messages and waits for the server's
acknowledgements, so the simulation does not wait for the server (a frame still in the slot when
the next arrives is replaced: the view drops frames rather than slowing the run). Each frame
sends ONE meshcat message for all vehicles: a `set_animation`
whose single clip moves every vehicle (and its wings) from the previous to the current pose over the
wall-clock time between two updates (see `scene`), with the simulated time on the clock node (the
page's readout, viz.overlay). Flowers and vehicles whose state changed are re-coloured (one
`set_property` each, only on a change) and, with `trails=True`, one line-segments object holding every
trail is re-sent once per `trail_period_s`. `batched=False` sends one `set_transform` per vehicle
and wing instead (3 N messages per update; kept to measure what batching saves).
"""
from __future__ import annotations

import sys
import threading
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
        # seconds: time spent in update() (the simulation's thread); sender_seconds: in the sender thread
        self.stats = {"updates": 0, "frames": 0, "sent_frames": 0, "dropped_frames": 0, "messages": 0, "bytes": 0,
                      "seconds": 0.0, "sender_seconds": 0.0}
        self._last_wall = -np.inf
        self._last_trail = -np.inf
        self._prev: dict | None = None
        self._trail: list[np.ndarray] = []
        self._flower_state = np.zeros(flowers.n, np.int8)
        self._lock = threading.Lock()           # guards the ZMQ socket
        self._cv = threading.Condition()
        self._slot: dict | None = None
        self._stop = False
        self._busy = False
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._shape = scene.scenario_shape(scenario)
        self._status = None                      # last vehicle states sent (colours, when not by temperature)
        self._t_prev: float | None = None
        from .overlay import legend_data
        temp = None
        if self.temperature_colours:
            temp = (scene.TEMP_RANGE_C[0], scene.TEMP_RANGE_C[1])
        self.legend = legend_data(scenario, flowers, mode="live", temperature_range_c=temp)
        try:
            for c in scene.static_commands(scenario, flowers, self.n, shape=self._shape, legend=self.legend):
                self._send(c)
            if self.trails:
                self._send(scene.set_object(f"{scene.ROOT}/trails", scene.trail_object([])))
        except BaseException:
            self.close()
            raise
        self._thread = threading.Thread(target=self._sender, name="fwmav-liveview", daemon=True)
        self._thread.start()
        if open_browser:
            webbrowser.open(self.url, new=2)

    @property
    def closed(self) -> bool:
        """True once close() ran (also after a send failure stopped the view)."""
        return self._closed

    @property
    def url(self) -> str:
        return self._server.web_url

    @property
    def zmq_url(self) -> str:
        return self._server.zmq_url

    def _send(self, cmd: dict) -> None:
        data = scene.pack(cmd)
        with self._lock:
            self._server.send(cmd, data)
        self.stats["messages"] += 1
        self.stats["bytes"] += len(data)

    def update(self, t: float, swarm, task=None) -> None:
        """One batched scene update from a Swarm (and a TaskModel); skipped (cheaply) when the last
        one was less than 1 / max_fps ago."""
        if self._closed:
            return
        if self._error is not None:          # the view stops, the simulation goes on
            err, self._error = self._error, None
            print(f"warning: live view stopped, sending to the meshcat server failed: {err}; the run goes on",
                  file=sys.stderr, flush=True)
            self.close()
            return
        self.stats["updates"] += 1
        now = time.perf_counter()
        if now - self._last_wall < self.min_interval_s:
            return
        frame = {"t": float(t), "wall": now, "pos": np.array(swarm.pos, float), "quat": np.array(swarm.quat, float),
                 "theta": np.array(swarm.theta, float), "phi": np.array(swarm.phi, float)}
        if self.temperature_colours:
            frame["T"] = np.max(swarm.T_case, axis=1)
        if task is not None and self.flowers.n:
            frame["state"] = scene.flower_state(task.flower_pollinated, task.flower_received)
        if task is not None and not self.temperature_colours:
            frame["status"] = np.array(task.status, int)
        with self._cv:
            if self._slot is not None:
                self.stats["dropped_frames"] += 1
            self._slot = frame
            self._cv.notify()
        self._last_wall = now
        self.stats["frames"] += 1
        self.stats["seconds"] += time.perf_counter() - now

    def _sender(self) -> None:
        while True:
            with self._cv:
                while self._slot is None and not self._stop:
                    self._cv.wait()
                frame, self._slot = self._slot, None
                self._busy = frame is not None
            if frame is None:
                return
            t0 = time.perf_counter()
            try:
                self._send_frame(frame)
            except BaseException as e:  # noqa: BLE001  (reported by the next update())
                self._error = e
                return
            finally:
                self._busy = False
            self.stats["sender_seconds"] += time.perf_counter() - t0

    def flush(self, timeout_s: float = 30.0) -> None:
        """Waits until the last frame handed to update() has been sent."""
        t_end = time.perf_counter() + timeout_s
        while (self._slot is not None or self._busy) and self._thread is not None and self._thread.is_alive():
            if time.perf_counter() > t_end:
                raise TimeoutError(f"live view: a frame was not sent within {timeout_s:g} s")
            time.sleep(0.002)

    def _send_frame(self, frame: dict) -> None:
        now = frame["wall"]
        pose = frame
        if self.temperature_colours:
            pose["rgb"] = scene.temperature_rgb(frame["T"])
        if self.batched:
            prev = self._prev or pose
            dt = float(np.clip(now - prev["wall"], 0.02, 0.5)) if self._prev is not None else 0.02
            times = np.array([0.0, dt])
            st = lambda k: np.stack([prev[k], pose[k]])   # noqa: E731
            tracks = scene.vehicle_tracks(times, st("pos"), st("quat"), times, st("theta"), st("phi"),
                                          body_rgb=st("rgb") if self.temperature_colours else None)
            tracks.append(scene.clock_track(times, [prev["t"], pose["t"]]))
            self._send(scene.animation_command(tracks))
        else:
            self._send_transforms(pose)
            self._send(scene.set_property(f"{scene.ROOT}/{scene.CLOCK_NODE}", "position", [pose["t"], 0.0, 0.0]))
        if "status" in frame:          # vehicle states: re-coloured on a change only (body and its marker)
            status = frame["status"]
            last = np.zeros(self.n, int) if self._status is None else self._status   # the scene starts airborne-coloured
            changed = np.flatnonzero(status != last)
            rgb = scene.vehicle_state_rgb(status)
            for j in changed:
                self._send(scene.set_property(f"{scene.ROOT}/vehicles/{scene.vehicle_name(int(j))}/body", "color",
                                              [float(x) for x in rgb[j]] + [1.0]))
            self._status = status
        if "state" in frame:
            state = frame["state"]
            for i in np.flatnonzero(state != self._flower_state):   # head and marker: one set_property
                rgb = scene.flower_rgb(self.flowers.species[i], state[i])
                self._send(scene.set_property(f"{scene.ROOT}/flowers/{scene.flower_name(i)}", "color",
                                              [float(x) for x in rgb] + [1.0]))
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
        self.stats["sent_frames"] += 1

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
                hx, hy, hz = self._shape.hinge_m
                mw[:3, 3] = (hx, sgn * hy, hz)
                self._send(set_transform(f"{ROOT}/vehicles/{v}/{v}_{side}", mw))

    def mark_ended(self, text: str) -> None:
        """Shows `text` (e.g. why the run ended) in the legend; the scene stays as the last frame left it."""
        if self._closed:
            return
        from .overlay import ended_command
        self.flush()
        self._send(ended_command(text, self.legend))

    def wait_until_interrupted(self, say=print) -> None:
        """Keeps the view (and its meshcat server) open until Ctrl-C or SIGTERM, for a live view kept
        open after its run."""
        import signal

        def _term(signum, frame):
            raise KeyboardInterrupt
        main = threading.current_thread() is threading.main_thread()
        old = signal.signal(signal.SIGTERM, _term) if main else None
        try:
            while not self._closed and (self._server.running or self._server.proc is None):
                time.sleep(0.5)
            if not self._closed:
                say("live view: the meshcat server stopped")
        except KeyboardInterrupt:
            pass
        finally:
            if main:
                signal.signal(signal.SIGTERM, old)

    def static_html(self) -> str:
        """meshcat's static export of the current scene (through the server)."""
        self.flush()
        with self._lock:
            return self._server.static_html()

    def close(self) -> None:
        """Sends the last pending frame, stops the sender thread and the meshcat server (if this view
        started it). Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._thread is not None:
            with self._cv:
                self._stop = True
                self._cv.notify()
            self._thread.join(timeout=30.0)
        self._server.close()

    def __enter__(self) -> "LiveView":
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


def _rotation_matrices(q_wxyz) -> np.ndarray:
    from ..swarm import rotation_matrices
    return rotation_matrices(np.asarray(q_wxyz, float))
