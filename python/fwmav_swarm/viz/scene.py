"""The meshcat scene of a pollination run: geometry, colours and the (lowered) meshcat commands.

Every function here returns plain meshcat commands (the dicts meshcat's Python API sends, see
`meshcat.commands`): the live view sends them to a meshcat server, the HTML export stores them in a
self-contained file. Scene tree (world frame: x, y on the ground, z up, metres):

    /meshcat/fwmav/field                 the field (green plate, top at z = 0)
    /meshcat/fwmav/hives/h<k>            hive pads
    /meshcat/fwmav/flowers/f<i>          one node per flower: its head (coloured by species and state) and marker
    /meshcat/fwmav/stems                 every flower's stem, one mesh
    /meshcat/fwmav/vehicles/v<j>         one node per vehicle (its pose): body with dampers, two wing nodes
    /meshcat/fwmav/vehicles/v<j>/body/marker   a marker of fixed screen size at the CoM (visible from afar)
    /meshcat/fwmav/fwmav_clock           empty: position.x = simulated time [s]; the legend (viz.overlay)
    /meshcat/fwmav/vehicles/v<j>/v<j>_wl, v<j>_wr   the wings, at their hinges (flap and pitch rotation)
    /meshcat/fwmav/trails                one line-segments object with every vehicle's trail (optional)

Motion of all vehicles (and flower colours, case-temperature colours) is carried by ONE meshcat
`set_animation` command whose single clip targets /meshcat/fwmav; its keyframe tracks address the
nodes by their unique names (three.js property bindings, e.g. `v0003.position`,
`v0003_wl.quaternion`, `f0012_head.material.color`) and hold flat Float32 arrays. That is one message
per frame for the live view and one message for a whole playback, whatever the number of vehicles.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import msgpack
import numpy as np
import umsgpack
from meshcat import geometry as g

# every colour comes from the one table shared by every plot and view (fwmav_swarm.colours)
from ..colours import (FIELD_RGB, FLOWER_STATES, FLOWER_WHITE, HIVE_RGB, SPECIES_RGB, STEM_RGB,  # noqa: F401
                       TEMP_RANGE_C, TRAIL_RGB, VEHICLE_RGB, VEHICLE_STATES, WING_RGB, css, flower_rgb, species_rgb,
                       temperature_rgb, vehicle_state_rgb)

ROOT = "/meshcat/fwmav"
# the animation is stored at its own node, inserted after every object: a meshcat server replays its
# scene tree depth first in insertion order, so a browser connecting later gets the objects first
ANIMATION_PATH = "/meshcat/zz_fwmav_animation"

# ---------------------------------------------------------------------------------------------------- vehicle geometry
# thesis vehicle (Table 6.1, sec. 5.4; docs/model.md "Frames and coordinates"), metres, body frame x fwd, y left, z up
BODY_SIZE_M = (0.016, 0.024, 0.040)     # core: two GM15 gearmotors side by side, electronics (drawn as a box)

FLOWER_HEAD_RADIUS_M = 0.05
# every vehicle also carries a marker: a square of MARKER_PX screen pixels at its CoM whatever the
# distance (three.js Points, sizeAttenuation off), in the body's colour, so a 3 g vehicle seen across a
# 12 m field is a few pixels wide, not a speck; near the camera the body (16 x 24 x 40 mm) hides it
MARKER_PX = 9.0
FLOWER_MARKER_PX = 5.0                  # the same for flower heads (5 cm spheres), smaller than a vehicle's
CLOCK_NODE = "fwmav_clock"              # its position.x is the simulated time [s] (animated); see overlay.py


@dataclass(frozen=True)
class VehicleShape:
    """What the view draws of a vehicle, read from its vehicle file (SI): the left wing hinge (right:
    y mirrored), the wing's root offset, length and mean chord, and the dampers (side, centre
    heights; none when the file has them disabled)."""
    hinge_m: tuple[float, float, float]
    wing_offset_m: float
    wing_length_m: float
    wing_chord_m: float
    damper_side_m: float
    damper_z_m: tuple[float, ...]

    @property
    def span_m(self) -> float:
        """Shaft to wing tip [m]."""
        return self.wing_offset_m + self.wing_length_m


def vehicle_shape(vehicle=None) -> VehicleShape:
    """The VehicleShape of a Vehicle (default: the shipped default vehicle)."""
    if vehicle is None:
        from ..vehicle import Vehicle
        vehicle = Vehicle.load()
    b, w, d = vehicle.p["body"], vehicle.p["wing"], vehicle.p["dampers"]
    return VehicleShape((b["shaft_forward_offset"], b["shaft_lateral_offset"], b["hinge_height"]),
                        w["offset"], w["length"], w["mean_chord"], d["plate_side"],
                        (d["height_top"], d["height_bottom"]) if d["enabled"] else ())


@lru_cache(maxsize=16)
def _shape_of_file(path: str) -> VehicleShape:
    from ..vehicle import Vehicle
    return vehicle_shape(Vehicle.load(path))


def scenario_shape(scenario) -> VehicleShape:
    """The VehicleShape of a scenario's vehicle (read once per vehicle file)."""
    return _shape_of_file(scenario.vehicle_path or scenario.swarm.vehicle)


def _hex(rgb) -> int:
    r, gg, b = (int(round(255 * min(1.0, max(0.0, float(c))))) for c in rgb)
    return (r << 16) | (gg << 8) | b


def flower_state(pollinated, received) -> np.ndarray:
    """State index per flower (FLOWER_STATES) from the pollinated flags and the pollen received."""
    pol = np.asarray(pollinated, bool)
    return np.where(pol, 2, np.where(np.asarray(received, float) > 0, 1, 0)).astype(np.int8)


def _boxes(centres, sizes):
    """Vertices and triangles of axis-aligned boxes."""
    corners = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    V, F = [], []
    for k, (c, s) in enumerate(zip(centres, sizes)):
        V.append(np.asarray(c) + corners * np.asarray(s))
        F.append(tris + 8 * k)
    return np.concatenate(V), np.concatenate(F)


def _mesh(name: str, vertices, faces, rgb, opacity: float = 1.0, matrix=None) -> dict:
    geom = g.TriangularMeshGeometry(vertices, faces)
    mat = g.MeshLambertMaterial(color=_hex(rgb), opacity=opacity)
    obj = g.Mesh(geom, mat).lower()
    obj["object"]["name"] = name
    if matrix is not None:
        obj["object"]["matrix"] = list(np.asarray(matrix, float).T.flatten())
    return obj


def _primitive(name: str, geometry, rgb, opacity: float = 1.0, matrix=None) -> dict:
    obj = g.Mesh(geometry, g.MeshLambertMaterial(color=_hex(rgb), opacity=opacity)).lower()
    obj["object"]["name"] = name
    if matrix is not None:
        obj["object"]["matrix"] = list(np.asarray(matrix, float).T.flatten())
    return obj


def set_object(path: str, obj: dict) -> dict:
    return {"type": "set_object", "object": obj, "path": path}


def set_transform(path: str, matrix) -> dict:
    return {"type": "set_transform", "path": path, "matrix": [float(x) for x in np.asarray(matrix, float).T.flatten()]}


def set_property(path: str, key: str, value) -> dict:
    return {"type": "set_property", "path": path, "property": key, "value": value}


def translation(x, y, z) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def vehicle_name(j: int) -> str:
    return f"v{j:04d}"


def flower_name(i: int) -> str:
    return f"f{i:04d}"


def vehicle_commands(j: int, shape: VehicleShape, body_rgb=VEHICLE_RGB) -> list[dict]:
    """The objects of vehicle j in its body frame: body and dampers (one mesh, one draw call) and the
    two wings at their hinges."""
    v = vehicle_name(j)
    p = f"{ROOT}/vehicles/{v}"
    s, t = shape.damper_side_m, 0.0015
    cen = [(0, 0, 0)] + [(0, 0, z) for z in shape.damper_z_m for _ in (0, 1)]
    siz = [BODY_SIZE_M] + [(s, t, s), (t, s, s)] * len(shape.damper_z_m)
    cmds = [set_object(f"{p}/body", _mesh(f"{v}_body", *_boxes(cen, siz), body_rgb)),
            set_object(f"{p}/body/marker", marker_object(f"{v}_marker", body_rgb))]
    r0, r1, c = shape.wing_offset_m, shape.span_m, shape.wing_chord_m
    hx, hy, hz = shape.hinge_m
    for side, sgn in (("wl", 1.0), ("wr", -1.0)):
        # wing frame at the hinge: span along +-y, chord down (-z) at zero flap and pitch; the
        # leading-edge spar runs from the shaft (r = 0) to the tip
        quad = np.array([[0, sgn * r0, 0], [0, sgn * r1, 0], [0, sgn * r1, -c], [0, sgn * r0, -c]])
        spar_v, spar_f = _boxes([(0, sgn * r1 / 2, 0)], [(0.002, r1, 0.002)])
        V = np.concatenate([quad, spar_v])
        Fc = np.concatenate([np.array([[0, 1, 2], [0, 2, 3]]), spar_f + 4])
        wp = f"{p}/{v}_{side}"
        cmds.append(set_transform(wp, translation(hx, sgn * hy, hz)))
        cmds.append(set_object(wp, _mesh(f"{v}_{side}_plate", V, Fc, WING_RGB)))
    return cmds


def marker_object(name: str, rgb, size_px: float = MARKER_PX, matrix=None) -> dict:
    """A one-point three.js Points object drawn as a square of size_px screen pixels whatever the
    distance (PointsMaterial with sizeAttenuation off; plain colour, no vertex colours)."""
    obj = g.Points(g.PointsGeometry(np.zeros((3, 1), np.float32)), g.PointsMaterial(size=size_px, color=_hex(rgb))).lower()
    mat = obj["materials"][0]
    mat["sizeAttenuation"], mat["vertexColors"] = False, False
    obj["object"]["name"] = name
    if matrix is not None:
        obj["object"]["matrix"] = list(np.asarray(matrix, float).T.flatten())
    return obj


def clock_commands(t_s: float = 0.0, legend: dict | None = None) -> list[dict]:
    """The clock node (an empty group below ROOT whose position.x is the simulated time [s], moved by
    the animation) and the legend the page's overlay draws (viz.overlay), stored on that node."""
    cmds = [set_property(f"{ROOT}/{CLOCK_NODE}", "position", [float(t_s), 0.0, 0.0]),
            set_property(f"{ROOT}/{CLOCK_NODE}", "visible", False)]
    if legend is not None:
        cmds.append(set_property(f"{ROOT}/{CLOCK_NODE}", "fwmav_legend", legend))
    return cmds


def clock_track(times, sim_times_s) -> dict:
    """The clock node's position.x = simulated time [s] at each animation time (linear in between)."""
    st = np.asarray(sim_times_s, float)
    return track(f"{CLOCK_NODE}.position", "vector3", times, np.stack([st, np.zeros_like(st), np.zeros_like(st)], 1))


def static_commands(scenario, flowers, n_vehicles: int, *, camera: bool = True,
                    shape: VehicleShape | None = None, legend: dict | None = None, t0_s: float = 0.0) -> list[dict]:
    """Field, hives, flowers (unvisited), the vehicles' objects, the clock and legend (see
    clock_commands) and the camera; meshcat's own grid and axes hidden."""
    shape = shape or scenario_shape(scenario)
    X, Y = (float(x) for x in scenario.world.field_size_m)
    cmds = [set_property("/Grid", "visible", False), set_property("/Axes", "visible", False)]
    cmds.append(set_object(f"{ROOT}/field", _primitive("field", g.Box([X, Y, 0.01]), FIELD_RGB,
                                                      matrix=translation(X / 2, Y / 2, -0.005))))
    rot_x = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])   # cylinder axis y -> z
    for k, h in enumerate(scenario.hives):
        m = translation(h.position_m[0], h.position_m[1], 0.01) @ rot_x
        cmds.append(set_object(f"{ROOT}/hives/h{k}", _primitive(f"hive{k}", g.Cylinder(0.02, h.radius_m), HIVE_RGB, matrix=m)))
    state0 = np.zeros(flowers.n, int)
    rgb = flower_rgb(flowers.species, state0)
    for i in range(flowers.n):
        x, y, z = (float(a) for a in flowers.pos[i])
        p = f"{ROOT}/flowers/{flower_name(i)}"
        cmds.append(set_transform(p, translation(x, y, 0.0)))
        cmds.append(set_object(f"{p}/head", flower_head(i, rgb[i], z)))
        cmds.append(set_object(f"{p}/marker", marker_object(f"{flower_name(i)}_marker", rgb[i], FLOWER_MARKER_PX,
                                                            translation(0, 0, z))))
    if flowers.n:   # every stem in one mesh (one draw call)
        P = np.asarray(flowers.pos, float)
        cen = np.stack([P[:, 0], P[:, 1], P[:, 2] / 2], 1)
        siz = np.stack([np.full(len(P), 0.01), np.full(len(P), 0.01), np.maximum(P[:, 2], 1e-3)], 1)
        cmds.append(set_object(f"{ROOT}/stems", _mesh("stems", *_boxes(cen, siz), STEM_RGB)))
    for j in range(int(n_vehicles)):
        cmds += vehicle_commands(j, shape)
    cmds += clock_commands(t0_s, legend)
    if camera:
        cmds += camera_commands(X, Y)
    return cmds


def flower_head(i: int, rgb, height_m: float) -> dict:
    return _primitive(f"{flower_name(i)}_head", g.Sphere(FLOWER_HEAD_RADIUS_M), rgb,
                      matrix=translation(0, 0, height_m))


def camera_commands(X: float, Y: float) -> list[dict]:
    """The field centred on meshcat's origin (the orbit controls turn about the origin), the camera
    south of it and above, seeing the whole field."""
    L = max(X, Y)
    return [set_transform(ROOT, translation(-X / 2, -Y / 2, 0.0)),
            # the camera node is in meshcat's y-up frame below /Cameras/default/rotated: (x, z, -y)
            set_property("/Cameras/default/rotated/<object>", "position", [0.0, 0.6 * L, 0.75 * L]),
            set_property("/Cameras/default/rotated/<object>", "far", float(20 * L + 100))]


# ---------------------------------------------------------------------------------------------------- motion
def body_quat_xyzw(quat_wxyz) -> np.ndarray:
    """(..., 4) three.js quaternions (x, y, z, w) from the simulator's (w, x, y, z)."""
    q = np.asarray(quat_wxyz, float)
    return np.concatenate([q[..., 1:4], q[..., :1]], axis=-1)


def wing_quats_xyzw(theta, phi) -> tuple[np.ndarray, np.ndarray]:
    """Wing rotations in the body frame, three.js (x, y, z, w), from flap theta and pitch phi [rad]
    (..., 2) left/right: left = Rz(-theta) Ry(phi), right = Rz(theta) Ry(phi) (docs/model.md: flap
    axis -+z, pitch about the spar, positive theta forward, positive phi trailing edge back)."""
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    out = []
    for k, sgn in ((0, -1.0), (1, 1.0)):
        w1, z1 = np.cos(sgn * th[..., k] / 2), np.sin(sgn * th[..., k] / 2)
        w2, y2 = np.cos(ph[..., k] / 2), np.sin(ph[..., k] / 2)
        out.append(np.stack([-z1 * y2, w1 * y2, w2 * z1, w1 * w2], axis=-1))
    return out[0], out[1]


F32 = 0x17          # msgpack extension type of a Float32Array (msgpack-lite in the viewer, meshcat.geometry)


def _f32(a) -> msgpack.ExtType:
    return msgpack.ExtType(F32, np.ascontiguousarray(a, dtype=np.float32).tobytes())


def track(name: str, kind: str, times, values, discrete: bool = False) -> dict:
    """A three.js keyframe track (JSON form with flat times/values, Float32 arrays)."""
    tr = {"name": name, "type": kind, "times": _f32(times), "values": _f32(np.asarray(values).reshape(-1))}
    if discrete:
        tr["interpolation"] = 2300      # THREE.InterpolateDiscrete
    return tr


def animation_command(tracks: list[dict], *, play: bool = True, repetitions: int = 1) -> dict:
    """One set_animation command: a single clip on ROOT holding all tracks (times in seconds, fps 1)."""
    return {"type": "set_animation", "path": ANIMATION_PATH,
            "animations": [{"path": ROOT, "clip": {"fps": 1.0, "name": "default", "tracks": tracks}}],
            "options": {"play": bool(play), "repetitions": int(repetitions)}}


def vehicle_tracks(times, pos, quat_wxyz, wing_times=None, theta=None, phi=None, body_rgb=None,
                   vehicles=None) -> list[dict]:
    """Tracks for vehicles: pos (T, N, 3) [m], quat (T, N, 4) w,x,y,z; wings theta, phi (Tw, N, 2) [rad]
    at wing_times; body_rgb (T, N, 3) colours of body and dampers (e.g. case temperature)."""
    pos = np.asarray(pos, float)
    N = pos.shape[1]
    idx = list(range(N)) if vehicles is None else list(vehicles)
    # every quantity converted to Float32 once, (N, T * k) rows, then cut per vehicle (large swarms)
    t_ext = _f32(times)
    series = [("", ".position", "vector3", t_ext, pos), ("", ".quaternion", "quaternion", t_ext, body_quat_xyzw(quat_wxyz))]
    if theta is not None:
        wl, wr = wing_quats_xyzw(theta, phi)
        w_ext = _f32(wing_times)
        series += [("_wl", ".quaternion", "quaternion", w_ext, wl), ("_wr", ".quaternion", "quaternion", w_ext, wr)]
    if body_rgb is not None:
        series.append(("_body", ".material.color", "color", t_ext, body_rgb))
        series.append(("_marker", ".material.color", "color", t_ext, body_rgb))
    rows = []
    for node, prop, kind, tx, arr in series:
        a = np.ascontiguousarray(np.swapaxes(np.asarray(arr), 0, 1), dtype=np.float32)   # (N, T, k)
        rows.append((node, prop, kind, tx, a.tobytes(), a[0].nbytes))
    out = []
    for j in idx:
        v = vehicle_name(j)
        for node, prop, kind, tx, buf, step in rows:
            out.append({"name": f"{v}{node}{prop}", "type": kind, "times": tx,
                        "values": msgpack.ExtType(F32, buf[j * step:(j + 1) * step])})
    return out


def vehicle_state_tracks(times, status) -> list[dict]:
    """Discrete colour tracks (body and marker) from each vehicle's task status (T, N)
    (colours.VEHICLE_STATES), keyframes where a vehicle's status changes."""
    status = np.asarray(status, int)
    out = []
    for j in range(status.shape[1]):
        ch = np.concatenate([[0], np.flatnonzero(np.diff(status[:, j])) + 1])
        rgb = vehicle_state_rgb(status[ch, j])
        for part in ("_body", "_marker"):
            out.append(track(f"{vehicle_name(j)}{part}.material.color", "color", np.asarray(times)[ch], rgb, discrete=True))
    return out


def flower_tracks(times, species, states) -> list[dict]:
    """Discrete colour tracks for flowers whose state changes: states (T, F) FLOWER_STATES indices."""
    states = np.asarray(states)
    out = []
    if states.size == 0:
        return out
    for i in np.flatnonzero(np.any(states != states[:1], axis=0)):
        ch = np.concatenate([[0], np.flatnonzero(np.diff(states[:, i])) + 1])
        for part in ("_head", "_marker"):
            out.append(track(f"{flower_name(i)}{part}.material.color", "color", np.asarray(times)[ch],
                             flower_rgb(species[i], states[ch, i]), discrete=True))
    return out


def trail_object(paths: list[np.ndarray], rgb=TRAIL_RGB) -> dict:
    """One LineSegments object holding every vehicle's trail (list of (K, 3) point arrays)."""
    segs = [np.stack([p[:-1], p[1:]], 1).reshape(-1, 3) for p in paths if len(p) >= 2]
    pts = np.concatenate(segs) if segs else np.zeros((2, 3))
    obj = g.LineSegments(g.PointsGeometry(pts.T.astype(np.float32)),
                         g.LineBasicMaterial(color=_hex(rgb), opacity=0.6)).lower()
    obj["object"]["name"] = "trails"
    return obj


def _ext(obj):
    if isinstance(obj, umsgpack.Ext):          # meshcat's geometry and our Float32 arrays
        return msgpack.ExtType(obj.type, obj.data)
    raise TypeError(f"cannot pack {type(obj).__name__} for meshcat")


def pack(cmd: dict) -> bytes:
    """msgpack bytes of a command (the C msgpack packer; meshcat's own is umsgpack, pure Python,
    ~10x slower for the thousands of tracks of a large swarm)."""
    return msgpack.packb(cmd, default=_ext)


__all__ = ["marker_object", "clock_commands", "clock_track", "vehicle_state_tracks", "vehicle_state_rgb", "VehicleShape", "vehicle_shape", "scenario_shape", "ROOT", "ANIMATION_PATH", "static_commands", "vehicle_commands", "vehicle_tracks", "flower_tracks",
           "animation_command", "trail_object", "temperature_rgb", "flower_rgb", "flower_state", "species_rgb",
           "wing_quats_xyzw", "body_quat_xyzw", "pack", "set_object", "set_transform", "set_property"]
