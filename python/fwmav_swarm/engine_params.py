"""Builds the engine's per-vehicle parameter struct from a Vehicle (all SI)."""
from __future__ import annotations

import numpy as np

from . import _engine
from . import effects as fx
from .vehicle import Vehicle, payload_parts, wing_geometry

# name -> engine code, from the compiled enums (cpp/include/fwmav/fields.hpp, FWMAV_MODES and
# FWMAV_WING_MODELS): "free", "bench", "prescribed"; "plate", "proof_mass"
MODES: dict[str, int] = {name: int(v) for name, v in _engine.Mode.__members__.items()}
WING_MODELS: dict[str, int] = {name: int(v) for name, v in _engine.WingModel.__members__.items()}


def motor_friction(k_a: float, R0: float, N: float, eta: float, I0: float, I_gb: float) -> float:
    """Viscous friction at the gearbox output [N m s/rad] from the unloaded currents of sec. 3.2.1.

    The motor alone draws I0 at 6 V: its friction torque k_a I0 at the no-load speed
    (6 - I0 R0)/k_a. The gearbox adds I_gb at 3 V, measured the same way. Both act on the motor
    side, so they reach the output through the gearbox like the motor torque: eta N^2. With this,
    the unloaded motor draws exactly I0 at 6 V (tests/test_physics.py)."""
    w6 = (6.0 - I0 * R0) / k_a
    w3 = (3.0 - (0.5 * I0 + I_gb) * R0) / k_a
    return eta * N * N * (k_a * I0 / w6 + k_a * I_gb / max(w3, 1.0))


def damper_plates(v: Vehicle):
    d = v.p["dampers"]
    if not d["enabled"]:
        return [], [], []
    centers, normals, areas = [], [], []
    for z in (d["height_top"], d["height_bottom"]):
        for nrm in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)):  # crossed plates
            centers += [0.0, 0.0, z]
            normals += list(nrm)
            areas.append(d["plate_side"] ** 2)
    return centers, normals, areas


def body_rigid(v: Vehicle, geom: dict):
    """Mass, CoM and inertia (about the CoM) of the non-flapping body, dampers and payload included.

    The body-frame origin is the CoM of the complete vehicle (dampers on, wings at rest), as in
    Table 6.1 and sec. 5.4."""
    b, d, w = v.p["body"], v.p["dampers"], v.p["wing"]
    m_w = geom["mass"]
    z_w = b["hinge_height"] - geom["com"][1]  # chord hangs down at rest
    m_d = d["mass_each"]
    m_core = b["total_mass"] - 2 * m_w - 2 * m_d
    z_core = -(2 * m_w * z_w + m_d * (d["height_top"] + d["height_bottom"])) / m_core
    parts = [(m_core, np.array([0, 0, z_core]), np.diag(b["inertia_diag"]))]
    if d["enabled"]:
        a = d["plate_side"]
        mp = m_d / 2  # two crossed plates per damper
        for z in (d["height_top"], d["height_bottom"]):
            # plate with normal x: I_xx = m a^2/6, I_yy = I_zz = m a^2/12; normal y likewise
            parts.append((mp, np.array([0, 0, z]), np.diag([mp * a * a / 6, mp * a * a / 12, mp * a * a / 12])))
            parts.append((mp, np.array([0, 0, z]), np.diag([mp * a * a / 12, mp * a * a / 6, mp * a * a / 12])))
    parts += payload_parts(v)  # flight payload: markers, tether, extra mass (vehicle.payload_parts)
    m = sum(p[0] for p in parts)
    c = sum(p[0] * p[1] for p in parts) / m
    I = np.zeros((3, 3))
    for mi, ci, Ii in parts:
        r = ci - c
        I += Ii + mi * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return m, c, I


def contact_points(v: Vehicle):
    d = v.p["dampers"]
    if d["enabled"]:
        z = d["height_bottom"] - d["plate_side"] / 2
        h = d["plate_side"] / 2
        return [h, 0, z, -h, 0, z, 0, h, z, 0, -h, z]
    # estimate: a 20 mm footprint 25 mm below the CoM for the vehicle without dampers
    return [0.01, 0.01, -0.025, -0.01, 0.01, -0.025, 0.01, -0.01, -0.025, -0.01, -0.01, -0.025]


def to_engine_params(v: Vehicle, mode: str = "free", wing_model: str = "plate",
                     proof_mass_inertia: float = 0.0, rng: np.random.Generator | None = None,
                     n_strips: int | None = None) -> "_engine.VehicleParams":
    """Engine parameters of one vehicle. With `rng`, samples this vehicle's motor friction and
    speed from the spreads of sec. 3.2.1 (vehicle-to-vehicle variation)."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {list(MODES)}, got {mode!r}")
    if wing_model not in WING_MODELS:
        raise ValueError(f"wing_model must be one of {list(WING_MODELS)}, got {wing_model!r}")
    P = _engine.VehicleParams()
    g = wing_geometry(v, n_strips)
    a, fl, th, env, b, w, gr = (v.p[k] for k in ("actuator", "flexure", "thermal", "environment", "body", "wing", "ground"))
    P.mode = MODES[mode]
    P.wing_model = [WING_MODELS[wing_model]] * 2
    P.rho, P.g, P.T_amb = env["air_density"], env["gravity"], env["ambient_temperature"]
    mb, cb, Ib = body_rigid(v, g)
    P.body_mass = float(mb)
    P.body_com = [float(x) for x in cb]
    P.body_inertia = [Ib[0, 0], Ib[1, 1], Ib[2, 2], Ib[0, 1], Ib[0, 2], Ib[1, 2]]
    P.hinge = [b["shaft_forward_offset"], b["shaft_lateral_offset"], b["hinge_height"]]
    P.n_strips = len(g["strip_r"])
    P.strip_r, P.strip_chord, P.strip_dr = list(g["strip_r"]), list(g["strip_chord"]), list(g["strip_dr"])
    P.x0_hat, P.cop_hat = w["pitch_axis_fraction"], w["cop_fraction"]
    P.wing_mass = float(g["mass"])
    P.wing_com = [float(x) for x in g["com"]]
    Ic = g["inertia_com"]
    P.wing_inertia = [Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[0, 2], Ic[1, 2]]
    P.hub_inertia = w["hub_inertia"]
    P.proof_mass_inertia = float(proof_mass_inertia)
    # pitch inertia seen by the stoppers: the plate plus its added air mass about the pitch axis
    # (eq. 2.11 at mid-chord), so the stopper restitution comes out as specified
    zm = (0.5 - w["pitch_axis_fraction"]) * g["strip_chord"]
    J_added = np.sum(v.p["environment"]["air_density"] * np.pi * g["strip_chord"] ** 2 / 4 * g["strip_dr"] * zm ** 2)
    P.pitch_inertia = float(g["J_pitch"] + J_added)
    P.gear_ratio, P.gear_eff = a["gear_ratio"], a["gear_efficiency"]
    P.R0, P.T0, P.J_m, P.K_s = a["winding_resistance"], th["T0"], a["rotor_inertia"], a["spring_stiffness"]
    P.V_supply = a["supply_voltage"]
    ka, I0, Igb = a["motor_constant"], a["unloaded_current"], a["gearbox_current"]
    kas, bms = [], []
    var = v.p["variation"]
    for _ in range(2):
        if rng is not None:
            I0_i = max(0.02, rng.normal(I0, var["unloaded_current_std"]))
            Igb_i = max(0.0, rng.normal(Igb, var["gearbox_current_std"]))
            ka_i = ka / max(0.5, rng.normal(1.0, var["no_load_speed_std_fraction"]))
        else:
            I0_i, Igb_i, ka_i = I0, Igb, ka
        kas.append(ka_i)
        bms.append(motor_friction(ka_i, a["winding_resistance"], a["gear_ratio"], a["gear_efficiency"], I0_i, Igb_i))
    P.k_a, P.b_m = kas, bms
    P.K_w, P.b_w = fl["stiffness"], fl["damping"]
    P.phi_stop, P.k_stop, P.e_stop = fl["stopper_angle"], fl["stopper_stiffness"], fl["stopper_restitution"]
    P.C1, P.C23, P.C23_heatsink = th["C1"], th["C23"], th["C23_heatsink"]
    P.R12_0, P.R12_min, P.R4, P.R_fin = th["R12"], th["R12_min"], th["R4"], th["R_fin"]
    P.heatsink = int(bool(th["heatsink"]))
    P.omega_filter_tau = th["speed_filter_tau"]
    P.case_limit_c, P.winding_limit_c = th["case_limit"], th["winding_limit"]
    c, n, ar = damper_plates(v)
    P.n_damper_plates, P.damper_center, P.damper_normal, P.damper_area = len(ar), c, n, ar
    P.damper_cd = v.p["dampers"]["drag_coefficient"]
    cp = contact_points(v)
    P.n_contacts, P.contact_points = len(cp) // 3, cp
    P.ground_k, P.ground_c, P.ground_mu, P.crash_speed = gr["stiffness"], gr["damping"], gr["friction"], gr["crash_speed"]
    on, p0, p1 = [0] * len(fx.EFFECTS), [0.0] * len(fx.EFFECTS), [0.0] * len(fx.EFFECTS)
    for e in fx.EFFECTS:
        st = v.effects.get(e.name)
        vals = st["params"] if st else [q.typical for q in e.params]
        on[e.index] = int(bool(st and st["on"]))
        p0[e.index] = float(vals[0])
        p1[e.index] = float(vals[1]) if len(vals) > 1 else 0.0
    P.effects_on, P.effects_p0, P.effects_p1 = on, p0, p1
    return P
