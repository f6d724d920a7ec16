"""SIGINT and SIGTERM to a running `fwmav-swarm run` keep what was simulated: the flight loop finishes
its control period, the recording and summary.json are written with "interrupted": true, and the exit
status is 128 + the signal (130 / 143)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fwmav_swarm.pollination.recording import load_recording

pytestmark = pytest.mark.slow


def _run_and_signal(tmp_path: Path, sig: int) -> tuple[int, Path, str]:
    out = tmp_path / f"run-{sig}"
    cmd = [sys.executable, "-m", "fwmav_swarm.cli", "run", "quick", "--out", str(out), "--duration", "170",
           "--set", "task.end_when_done=false", "--no-progress"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ, PYTHONUNBUFFERED="1"))
    t0 = time.time()
    # wait until the flight has started (the calibration is cached in the output directory first)
    while not (out / "calibration.yaml").exists() and time.time() - t0 < 300:
        time.sleep(0.2)
    time.sleep(4.0)
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=300)
    return p.returncode, out, stdout + stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_keeps_the_recording_and_summary(tmp_path, sig):
    rc, out, text = _run_and_signal(tmp_path, sig)
    assert rc == 128 + int(sig), text
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] is True and s["end_reason"] == "interrupted" and s["signal"] == signal.Signals(sig).name
    assert 0 < s["sim_seconds"] < 170
    rec = load_recording(out / "recording.h5")
    assert rec.time[-1] == pytest.approx(s["sim_seconds"], abs=0.05)
    assert not list(out.glob(".recording.h5.tmp*"))
