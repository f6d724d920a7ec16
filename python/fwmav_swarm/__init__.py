"""fwmav-swarm: batched simulation of resonant, motor-driven flapping-wing micro air vehicles."""

__version__ = "0.2.2"  # 0.2.2: the averaged model, the inverse calibration, the mocap attitude and the turbulence in C++, which move runs by rounding (2026-12-24, sixth session); 0.2.1: turbulence written out per component (WindField.at_many), which moves runs in turbulence by rounding (2026-12-24); 0.2.0: the 0.29985 ms default substep and whole-substep control periods; checkpoints of another version are refused

from .vehicle import Vehicle, VehicleFileError, beta_planform, wing_geometry  # noqa: E402
from .swarm import DEFAULT_DT, EVENT_BITS, Swarm  # noqa: E402

__all__ = ["Vehicle", "VehicleFileError", "Swarm", "DEFAULT_DT", "EVENT_BITS", "beta_planform", "wing_geometry"]
