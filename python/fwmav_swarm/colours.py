"""The one colour table of every plot and view (RGB in [0, 1]).

The meshcat scene (`viz.scene`: live view, playback, HTML export), the CPU snapshot
(`viz.snapshot.render_rgb`), the run's plots (`trajectories.png`, `temperatures.png`) and the
view's legend all take their colours from here, so a species, a flower state or a vehicle state has
the same colour everywhere.

    species_rgb(k)                 flower species k (cycles through SPECIES_RGB)
    flower_rgb(species, state)     the species colour, paler the less pollinated (FLOWER_STATES)
    vehicle_state_rgb(status)      by task status (pollination.task.Status): VEHICLE_STATES
    temperature_rgb(T_c, lo, hi)   case temperature: blue (lo) -> green -> yellow -> red (hi)
"""
from __future__ import annotations

import numpy as np

FIELD_RGB = (0.30, 0.55, 0.22)
HIVE_RGB = (0.85, 0.65, 0.15)
STEM_RGB = (0.15, 0.45, 0.10)
TRAIL_RGB = (1.0, 1.0, 1.0)
WING_RGB = (0.92, 0.96, 1.0)             # opaque: a transparent double-sided mesh costs two draw calls

# flower species, in the order of the scenario's flowers.species (clover, vetch, phacelia, ... in the
# shipped scenarios). None is orange or grey (the vehicles' colours) or green (the field).
SPECIES_RGB = ((0.90, 0.10, 0.75), (0.20, 0.35, 0.95), (0.95, 0.85, 0.10), (0.10, 0.80, 0.85),
               (0.55, 0.15, 0.85), (0.60, 0.30, 0.10))
# flower state -> share of white mixed into the species colour
FLOWER_STATES = ("unvisited", "pollen_received", "pollinated")
FLOWER_WHITE = (0.70, 0.35, 0.0)

# vehicle states (pollination.task.Status values) -> (label, colour)
VEHICLE_RGB = (1.0, 0.45, 0.0)           # orange: airborne (and every vehicle when no task is known)
VEHICLE_STATES = (
    ("airborne", (0, ), VEHICLE_RGB),
    ("resting (on the hive or the ground)", (1, 2), (1.0, 0.80, 0.45)),
    ("out (crashed, burnt out, diverged)", (3, 4, 5), (0.30, 0.30, 0.30)),
)
TEMP_RANGE_C = (25.0, 80.0)              # case-temperature colour scale: blue at ambient .. red at the limit
_TEMP_STOPS = ((0.15, 0.35, 1.0), (0.1, 0.85, 0.3), (1.0, 0.9, 0.1), (1.0, 0.1, 0.05))


def species_rgb(species: int) -> tuple[float, float, float]:
    return SPECIES_RGB[int(species) % len(SPECIES_RGB)]


def flower_rgb(species, state) -> np.ndarray:
    """(..., 3) RGB of flowers by species index and state (0 unvisited, 1 pollen received,
    2 pollinated): the species colour, paler the less pollinated."""
    base = np.asarray(SPECIES_RGB, float)[np.asarray(species, int) % len(SPECIES_RGB)]
    w = np.asarray(FLOWER_WHITE, float)[np.asarray(state, int)][..., None]
    return (1.0 - w) * base + w


def vehicle_state_rgb(status) -> np.ndarray:
    """(..., 3) RGB of vehicles by task status (pollination.task.Status as integers)."""
    lut = np.zeros((8, 3))
    for _, codes, rgb in VEHICLE_STATES:
        lut[list(codes)] = rgb
    s = np.asarray(status, int)
    if s.size and (s.min() < 0 or s.max() >= len(lut)):
        raise ValueError(f"vehicle status: expected codes 0..5 (pollination.task.Status), got {s.min()}..{s.max()}")
    return lut[s]


def temperature_rgb(T_c, lo_c: float = TEMP_RANGE_C[0], hi_c: float = TEMP_RANGE_C[1]) -> np.ndarray:
    """(..., 3) RGB of case temperatures [°C]: blue (lo) -> green -> yellow -> red (hi and above)."""
    x = np.clip((np.asarray(T_c, float) - lo_c) / max(hi_c - lo_c, 1e-9), 0.0, 1.0)[..., None]
    stops = np.asarray(_TEMP_STOPS)
    k = np.minimum((x * 3).astype(int), 2)
    f = x * 3 - k
    return (1 - f) * stops[k[..., 0]] + f * stops[k[..., 0] + 1]


def css(rgb) -> str:
    """'#rrggbb' of an RGB triple in [0, 1] (the legend's swatches)."""
    r, g, b = (int(round(255 * min(1.0, max(0.0, float(c))))) for c in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


__all__ = ["FIELD_RGB", "HIVE_RGB", "STEM_RGB", "TRAIL_RGB", "WING_RGB", "SPECIES_RGB", "FLOWER_STATES",
           "FLOWER_WHITE", "VEHICLE_RGB", "VEHICLE_STATES", "TEMP_RANGE_C", "species_rgb", "flower_rgb",
           "vehicle_state_rgb", "temperature_rgb", "css"]
