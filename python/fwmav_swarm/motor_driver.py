"""The motor driver between controller and motor (sec. 4.6.5, 6.2): an input voltage V_in in [0, 5] V
drives the motor with (V_in - 2.5) / 2.5 x the supply voltage, so V_in = 2.5 V is zero output.

A sinusoidal drive is V_in = V_b + V_pp / 2 sin(2 pi f t): V_b is the bias (2.5 = no DC), V_pp the
peak-to-peak input."""
from __future__ import annotations

import math

DRIVER_NEUTRAL_V = 2.5   # [V] driver input that gives zero motor voltage (the engine's driver model alike)
DRIVER_HALF_SPAN_V = 2.5  # [V] input swing from neutral to the full supply voltage
BENCH_SUPPLY_V = 10.0    # [V] motor driver supply on the bench (sec. 4.6.5, MODEL_REFERENCE sec. 7)


def vpp_for_motor_vrms(v_rms: float, supply_v: float) -> float:
    """Driver input pk-pk [V] for a sinusoidal motor voltage of v_rms [V] at the given supply [V]."""
    return 2.0 * DRIVER_HALF_SPAN_V * v_rms * math.sqrt(2.0) / supply_v
