"""Flight control of one agent per vehicle, vectorised over agents (docs/control.md).

- `calibration`: the sec. 6.2 load-cell calibration of each vehicle and its inversion
  (`fwmav-swarm calibrate`);
- `sensing`: motion capture (120 Hz, latency, noise), the optional IMU and the motor electronics;
- `pid`: the cascaded PID stack (`Controller`, `Gains`) and missions (`Mission`, `fly`).
"""
from .calibration import Calibration, run_calibration
from .pid import Controller, Gains, Mission, fly
from .sensing import ImuConfig, Measurement, MocapConfig, Sensors

__all__ = ["Calibration", "Controller", "Gains", "ImuConfig", "Measurement", "Mission", "MocapConfig", "Sensors",
           "fly", "run_calibration"]
