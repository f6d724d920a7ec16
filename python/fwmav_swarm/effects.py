"""The library of physical effects beyond the thesis's baseline model.

Each effect is a named, parameterised term of the C++ engine (cpp/include/fwmav/fields.hpp, table
FWMAV_EFFECTS; compiled as fwmav_swarm._engine.Effect) that can be switched on or off per vehicle.
Names are stable: the discrepancy workflow searches over them. Each effect's index into the engine's
effect arrays is read from the compiled enum by name; importing this module fails if an effect here
has no engine twin or the engine has one that is not described here.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from . import _engine


@dataclass(frozen=True)
class EffectParam:
    name: str
    unit: str
    typical: float
    range: tuple[float, float]


@dataclass(frozen=True)
class EffectSpec:
    name: str
    description: str
    experiments: tuple[str, ...]
    params: tuple[EffectParam, ...] = field(default_factory=tuple)

    @property
    def index(self) -> int:
        """Position in the engine's effect arrays (VehicleParams.effects_on/_p0/_p1), from _engine.Effect."""
        return int(_engine.Effect.__members__[self.name])

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "experiments": list(self.experiments),
            "params": [
                {"name": p.name, "unit": p.unit, "typical": p.typical, "range": list(p.range)}
                for p in self.params
            ],
        }


EFFECTS: tuple[EffectSpec, ...] = (
    EffectSpec("winding_temp_coeff",
               "Winding resistance rises with winding temperature, R = R0 (1 + alpha (T_w - T0)) (eq. 3.4): current, torque and lift fall as the motor heats.",
               ("thermal", "bench", "hover"),
               (EffectParam("alpha", "1/K", 3.42e-3, (0.0, 6e-3)),)),
    EffectSpec("bushing_friction_heat",
               "Friction in the shaft bushing heats the case in proportion to the effective speed (sec. 3.6.3).",
               ("thermal",),
               (EffectParam("m", "W/rpm", 5e-6, (0.0, 5e-5)),)),
    EffectSpec("speed_dependent_convection",
               "Forced convection in the air gap: R12 = 33.29 - slope * omega falls with speed (eq. 3.5).",
               ("thermal",),
               (EffectParam("slope", "K/W/rpm", 0.034, (0.0, 0.05)),)),
    EffectSpec("spring_asymmetry",
               "The torsional spring is stiffer coiling than uncoiling: K = K_s (1 +- a/2) (sec. 5.2, Fig. 5.2: 22 % at 45 deg).",
               ("bench", "proof_mass"),
               (EffectParam("asymmetry", "-", 0.22, (0.0, 0.5)),)),
    EffectSpec("spring_deflection_limit",
               "The spring stiffens past its deflection limit (about 132 deg pk-pk, sec. 5.2), so amplitude saturates.",
               ("proof_mass", "bench"),
               (EffectParam("theta_limit", "rad", 1.1519, (0.2, 1.6)),
                EffectParam("gain", "-", 5.0, (0.0, 50.0)))),
    EffectSpec("gearbox_wear",
               "Wear of the plastic gearbox lowers its efficiency, and lift by about 10-15 % over a set of experiments (sec. 4.6.6, 5.2).",
               ("bench", "proof_mass", "hover"),
               (EffectParam("wear", "-", 0.12, (0.0, 0.5)),)),
    EffectSpec("stroke_plane_compliance",
               "Vertical compliance of the wing mount: lift pushes the wing up mid-stroke and it drops at reversal, an inertial lift dip (sec. 2.4, Fig. 2.7-2.10).",
               ("bench",),
               (EffectParam("natural_frequency", "Hz", 60.0, (20.0, 200.0)),
                EffectParam("damping_ratio", "-", 0.2, (0.01, 1.0)))),
    EffectSpec("twist_lift_factor",
               "3D twist of flexible wings, or any lift/drag mismatch of the quasi-steady model, as the thesis's L_correct / D_correct (sec. 4.7.1, Table 4.6): each strip's translational force is split into lift (perpendicular to its air-relative velocity) and drag (along it), scaled by lift_factor and drag_factor; the rotational force and added mass are unchanged. A drag factor > 1 leaves lift unchanged and raises the aerodynamic power.",
               ("bench", "hover"),
               (EffectParam("lift_factor", "-", 1.353, (0.5, 2.0)),
                EffectParam("drag_factor", "-", 1.0, (0.5, 2.0)))),
    EffectSpec("wake_capture",
               "Wake capture after stroke reversal raises the translational force early in each half-stroke (neglected in sec. 2.3, up to 10 %).",
               ("bench",),
               (EffectParam("gain", "-", 0.1, (0.0, 0.5)),
                EffectParam("decay", "period", 0.1, (0.01, 0.5)))),
    EffectSpec("stopper_rebound",
               "The wing rebounds from its pitch stoppers instead of resting on them (sec. 2.4).",
               ("bench",),
               (EffectParam("restitution", "-", 0.4, (0.0, 0.95)),)),
)

BY_NAME = {e.name: e for e in EFFECTS}


def _check_against_engine() -> None:
    """Every effect here has an engine twin of the same name and vice versa, listed in index order."""
    engine = list(_engine.Effect.__members__)
    here = [e.name for e in EFFECTS]
    if here != engine:
        missing = [n for n in engine if n not in BY_NAME]
        extra = [n for n in here if n not in engine]
        raise ImportError(
            "fwmav_swarm.effects and the compiled engine (_engine.Effect, cpp/include/fwmav/fields.hpp "
            f"FWMAV_EFFECTS) disagree: engine effects without an EffectSpec: {missing}; EffectSpecs "
            f"without an engine effect: {extra}; order here {here} vs engine {engine}")


_check_against_engine()


def get(name: str) -> EffectSpec:
    try:
        return BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown effect {name!r}; known effects: {', '.join(BY_NAME)}") from None
