"""A meshcat server on localhost, started as a subprocess and stopped again, and the ZMQ link to it.

    srv = MeshcatServer()            # starts meshcat's server (ports 6000+ / 7000+) with the /fwmav/ page
    srv.web_url                      # http://127.0.0.1:7000/fwmav/  (what the browser opens: legend, clock)
    srv.send(cmd)                    # one lowered meshcat command (a dict), one ZMQ round trip
    srv.close()                      # kills the subprocess (also at interpreter exit)

`MeshcatServer(zmq_url="tcp://127.0.0.1:6000")` joins a running server instead (not stopped by close).
meshcat's own `Visualizer()` starts the same server but never stops it before the interpreter exits
and reads its stderr through a pipe nobody drains; this class sends stderr to /dev/null and kills the
process in `close()` (and at interpreter exit); on Linux the server also gets SIGKILL when the
process that started it dies (prctl PR_SET_PDEATHSIG), so a killed run leaves no server behind.
"""
from __future__ import annotations

import atexit
import os
import subprocess
import sys
import time


class MeshcatServerError(RuntimeError):
    pass


def _die_with_parent() -> None:
    """In the child before exec (Linux): SIGKILL when the parent exits, however it exits (also on
    SIGTERM/SIGKILL of the parent, where atexit does not run)."""
    try:
        import ctypes
        import signal
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))   # PR_SET_PDEATHSIG
    except Exception:  # noqa: BLE001  (not Linux: close() and atexit remain)
        pass


class MeshcatServer:
    def __init__(self, zmq_url: str | None = None, timeout_s: float = 20.0):
        import zmq

        self.proc: subprocess.Popen | None = None
        self._ctx = zmq.Context.instance()
        self._sock = None
        self._closed = False
        if zmq_url is None:
            self.proc, self.zmq_url, self.web_url = self._start(timeout_s)
            atexit.register(self.close)
        else:
            self.zmq_url = str(zmq_url)
            self._connect()
            self.web_url = self._request(b"url", timeout_s).decode("utf-8")
            self._connect()         # meshcat reconnects after asking for the URL (see meshcat.visualizer)

    @staticmethod
    def _start(timeout_s: float):
        from meshcat.servers.zmqserver import match_web_url, match_zmq_url

        env = dict(os.environ)
        proc = subprocess.Popen([sys.executable, "-u", "-m", "fwmav_swarm.viz.meshcat_page"], stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, env=env, start_new_session=True,
                                preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
        t0 = time.monotonic()
        lines: list[str] = []
        zmq_url = web_url = None
        while web_url is None:
            line = proc.stdout.readline().decode("utf-8", "replace").strip()
            if not line and proc.poll() is not None:
                raise MeshcatServerError(f"the meshcat server exited with status {proc.returncode} before "
                                         f"reporting its URLs (output: {lines!r})")
            if line:
                lines.append(line)
            if line.startswith("zmq_url="):
                zmq_url = match_zmq_url(line)
            elif line.startswith("web_url="):
                web_url = match_web_url(line)
            if time.monotonic() - t0 > timeout_s:
                proc.kill()
                proc.wait()
                raise MeshcatServerError(f"the meshcat server did not report its URLs within {timeout_s:g} s")
        proc.stdout.close()
        return proc, zmq_url, web_url

    def _connect(self) -> None:
        import zmq
        if self._sock is not None:
            self._sock.close(linger=0)
        self._sock = self._ctx.socket(zmq.REQ)
        self._sock.setsockopt(zmq.LINGER, 0)
        self._sock.connect(self.zmq_url)

    def _request(self, frame: bytes, timeout_s: float) -> bytes:
        self._ensure()
        self._sock.send(frame)
        if not self._sock.poll(int(timeout_s * 1000)):
            raise MeshcatServerError(f"no answer from the meshcat server at {self.zmq_url} within {timeout_s:g} s")
        return self._sock.recv()

    def _ensure(self) -> None:
        if self._closed:
            raise MeshcatServerError("the meshcat connection is closed")
        if self._sock is None:
            self._connect()

    def send(self, cmd: dict, packed: bytes | None = None, timeout_s: float = 30.0) -> None:
        """Sends one lowered command; waits for the server's acknowledgement."""
        self._ensure()
        if packed is None:
            from .scene import pack
            packed = pack(cmd)
        data = packed
        self._sock.send_multipart([cmd["type"].encode(), cmd.get("path", "").encode(), data])
        if not self._sock.poll(int(timeout_s * 1000)):
            raise MeshcatServerError(f"the meshcat server at {self.zmq_url} did not acknowledge a {cmd['type']} "
                                     f"within {timeout_s:g} s")
        reply = self._sock.recv()
        if reply != b"ok":
            raise MeshcatServerError(f"meshcat server: {reply.decode('utf-8', 'replace')}")

    def wait_for_browser(self, timeout_s: float | None = None) -> bool:
        """Blocks until a browser has connected (True) or timeout_s has passed (False)."""
        self._ensure()
        self._sock.send(b"wait")
        ok = self._sock.poll(None if timeout_s is None else int(timeout_s * 1000))
        if ok:
            self._sock.recv()
            return True
        self._connect()             # a REQ socket with an unanswered request cannot send again
        return False

    def static_html(self) -> str:
        """meshcat's own static export of the server's scene (fetch-based template)."""
        return self._request(b"get_scene", 60.0).decode("utf-8")

    @property
    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def close(self) -> None:
        """Closes the link and stops the server if this object started it. Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._sock is not None:
            self._sock.close(linger=0)
            self._sock = None
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
        try:
            atexit.unregister(self.close)
        except Exception:  # noqa: BLE001
            pass

    def __enter__(self) -> "MeshcatServer":
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False
