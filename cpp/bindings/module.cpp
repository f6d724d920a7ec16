// The only place that knows about Python: exposes the engine's buffers as numpy views (no copies),
// releases the GIL while stepping.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "fwmav/aero.hpp"
#include "fwmav/averaged.hpp"
#include "fwmav/dynamics.hpp"
#include "fwmav/engine.hpp"
#include "fwmav/fields.hpp"
#include "fwmav/inversion.hpp"
#include "fwmav/mocap.hpp"
#include "fwmav/neighbours.hpp"
#include "fwmav/pid.hpp"
#include "fwmav/thermal.hpp"
#include "fwmav/turbulence.hpp"

namespace py = pybind11;
using namespace fwmav;

namespace {

template <class T>
py::array view(py::object owner, std::vector<T>& v, py::ssize_t n, py::ssize_t k) {
  if (k == 1) return py::array_t<T>({n}, {(py::ssize_t)sizeof(T)}, v.data(), owner);
  return py::array_t<T>({n, k}, {(py::ssize_t)(k * sizeof(T)), (py::ssize_t)sizeof(T)}, v.data(), owner);
}

// Python-facing type names of the VehicleParams fields (PARAM_FIELDS[name]["type"]).
constexpr const char* type_name(const int*) { return "int"; }
constexpr const char* type_name(const double*) { return "double"; }
constexpr const char* type_name(const ft::int2*) { return "int[2]"; }
constexpr const char* type_name(const ft::real2*) { return "double[2]"; }
constexpr const char* type_name(const ft::real3*) { return "double[3]"; }
constexpr const char* type_name(const ft::real6*) { return "double[6]"; }
constexpr const char* type_name(const ft::reals*) { return "list[double]"; }

// DriveMode from the int codes the Python layer passes (0 sine, 1 volts, 2 current loop).
DriveMode drive_mode(int code, const char* where) {
  switch (code) {
#define FWMAV_X(cpp, pyname, code, doc) case code: return DriveMode::cpp;
    FWMAV_DRIVE_MODES(FWMAV_X)
#undef FWMAV_X
  }
  throw py::value_error(std::string(where) + ": drive mode must be 0 (sine), 1 (volts) or 2 (current loop), got " +
                        std::to_string(code));
}


// One array of the averaged kernel from `arrays` (averaged_step): C-contiguous, of dtype T, n * width
// elements. Never converted or copied: the kernel writes the caller's memory in place, so a copy would
// silently lose its results.
template <class T>
T* kernel_array(const py::dict& arrays, const char* name, py::ssize_t n, py::ssize_t width, bool writable) {
  const std::string where = std::string("averaged_step: array '") + name + "'";
  if (!arrays.contains(name)) throw py::key_error(where + " is missing");
  py::object o = arrays[name];
  if (!py::isinstance<py::array>(o)) throw py::type_error(where + ": expected a numpy array");
  py::array a = o.cast<py::array>();
  if (!py::isinstance<py::array_t<T>>(a))   // equivalent dtype (an unpickled array's dtype is another object)
    throw py::type_error(where + ": expected dtype " + std::string(py::str(py::dtype::of<T>())) + ", got " +
                         std::string(py::str(a.dtype())));
  if (!(a.flags() & py::array::c_style)) throw py::value_error(where + ": expected a C-contiguous array");
  if (a.size() != n * width)
    throw py::value_error(where + ": expected " + std::to_string(n) + " x " + std::to_string(width) + " elements, got " +
                          std::to_string(a.size()));
  if (writable && !a.writeable()) throw py::value_error(where + ": expected a writeable array");
  return static_cast<T*>(writable ? a.mutable_data() : const_cast<void*>(a.data()));
}

}  // namespace

PYBIND11_MODULE(_engine, m) {
  m.doc() = "fwmav-swarm batched C++ engine (thin bindings; see fwmav_swarm.swarm for the API)";

  // ---- enums (fields.hpp tables); Python names are the public, stable ones
  py::enum_<Mode>(m, "Mode", "Operating mode of one vehicle (VehicleParams.mode)")
#define FWMAV_X(cpp, pyname, code, doc) .value(#pyname, Mode::cpp, doc)
      FWMAV_MODES(FWMAV_X)
#undef FWMAV_X
      ;
  py::enum_<WingModel>(m, "WingModel", "Wing model of one wing (VehicleParams.wing_model)")
#define FWMAV_X(cpp, pyname, code, doc) .value(#pyname, WingModel::cpp, doc)
      FWMAV_WING_MODELS(FWMAV_X)
#undef FWMAV_X
      ;
  py::enum_<DriveMode>(m, "DriveMode", "How the motor voltage is set (Engine.set_drive_all's first array)")
#define FWMAV_X(cpp, pyname, code, doc) .value(#pyname, DriveMode::cpp, doc)
      FWMAV_DRIVE_MODES(FWMAV_X)
#undef FWMAV_X
      ;
  py::enum_<Effect>(m, "Effect", "Library effects: index into VehicleParams.effects_on/_p0/_p1")
#define FWMAV_X(name, doc) .value(#name, effect::name, doc)
      FWMAV_EFFECTS(FWMAV_X)
#undef FWMAV_X
      ;
  m.attr("N_EFFECTS") = kNumEffects;

  py::class_<VehicleParams> vp(m, "VehicleParams");
  vp.def(py::init<>())
#define FWMAV_X(type, name, unit, doc, ...) .def_readwrite(#name, &VehicleParams::name, doc " [" unit "]")
      FWMAV_PARAM_FIELDS(FWMAV_X)
#undef FWMAV_X
      .def_property("effects_on", [](const VehicleParams& p) { return p.effects.on; },
                    [](VehicleParams& p, const std::array<int, kNumEffects>& v) { p.effects.on = v; })
      .def_property("effects_p0", [](const VehicleParams& p) { return p.effects.p0; },
                    [](VehicleParams& p, const std::array<double, kNumEffects>& v) { p.effects.p0 = v; })
      .def_property("effects_p1", [](const VehicleParams& p) { return p.effects.p1; },
                    [](VehicleParams& p, const std::array<double, kNumEffects>& v) { p.effects.p1 = v; });

  // ---- the field tables, for Python to read instead of copying
  {
    const VehicleParams defaults;
    py::dict pf;  // name -> {type, unit, doc, default}
#define FWMAV_X(type, name, unit, doc, ...)                                                  \
    pf[#name] = py::dict(py::arg("type") = type_name(&defaults.name), py::arg("unit") = unit, py::arg("doc") = doc, \
                         py::arg("default") = py::cast(defaults.name));
    FWMAV_PARAM_FIELDS(FWMAV_X)
#undef FWMAV_X
    m.attr("PARAM_FIELDS") = pf;
  }
  py::dict layout, state_units;
#define FWMAV_X(offset, name, width, unit, doc) \
  layout[#name] = py::make_tuple(sx::offset, width); state_units[#name] = py::make_tuple(unit, doc);
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
  m.attr("STATE_LAYOUT") = layout;      // slot name -> (offset, width) in the state vector
  m.attr("STATE_UNITS") = state_units;  // slot name -> (unit, doc)
  m.attr("N_STATE") = sx::kN;
  // every per-vehicle buffer of the Engine (the views below): name -> (width, unit, doc); together
  // with the drive and the parameters they are the engine's whole state (Swarm.get_state)
  py::dict buffers;
#define FWMAV_X(offset, name, width, unit, doc) buffers[#name] = py::make_tuple(width, unit, doc);
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) buffers[#name] = py::make_tuple(width, unit, doc);
  FWMAV_ENGINE_BUFFERS(FWMAV_X)
  FWMAV_OUTPUT_BUFFERS(FWMAV_X)
  FWMAV_ACCUMULATOR_BUFFERS(FWMAV_X)
#undef FWMAV_X
  buffers["events"] = py::make_tuple(1, "bits", "event bits per vehicle (EVENT_BITS)");
  buffers["active"] = py::make_tuple(1, "-", "1 while integrated, 0 once diverged");
  m.attr("ENGINE_BUFFERS") = buffers;
  m.attr("MAX_STRIPS") = kMaxStrips;
  py::dict ev;
#define FWMAV_X(cpp, pyname, bit, doc) ev[#pyname] = (int)cpp;
  FWMAV_EVENTS(FWMAV_X)
#undef FWMAV_X
  m.attr("EVENT_BITS") = ev;
  py::dict sf;
  sf["time"] = py::make_tuple((int)Engine::kSnapTime, 1);
  sf["pos"] = py::make_tuple((int)Engine::kSnapPos, 3);
  sf["quat"] = py::make_tuple((int)Engine::kSnapQuat, 4);
  sf["omega"] = py::make_tuple((int)Engine::kSnapOmega, 3);
  sf["theta"] = py::make_tuple((int)Engine::kSnapTheta, 2);
  sf["phi"] = py::make_tuple((int)Engine::kSnapPhi, 2);
  sf["T_case"] = py::make_tuple((int)Engine::kSnapTc, 2);
  sf["current"] = py::make_tuple((int)Engine::kSnapCurrent, 2);
  m.attr("SNAP_FIELDS") = sf;   // name -> (first column, width) of step_sampled's snapshots
  m.attr("SNAP_WIDTH") = (int)Engine::kSnapWidth;

  // ---- simulation.fidelity averaged (averaged.hpp): a stateless kernel over the caller's arrays
  py::dict avf;
#define FWMAV_X(name, width, unit, doc) avf[#name] = py::make_tuple(width, unit, doc, "param");
  FWMAV_AVERAGED_PARAMS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) avf[#name] = py::make_tuple(width, unit, doc, "input");
  FWMAV_AVERAGED_INPUTS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) avf[#name] = py::make_tuple(width, unit, doc, "state");
  FWMAV_AVERAGED_STATE(FWMAV_X)
#undef FWMAV_X
  m.attr("AVERAGED_FIELDS") = avf;   // name -> (width, unit, doc, kind) of averaged_step's float64 arrays
  m.def("averaged_step", [](py::dict arrays, int k, double dt, int n_sub, py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> at,
                            int threads) {
    const py::ssize_t n = arrays.contains("mass") ? py::len(arrays["mass"]) : 0;
    AveragedArrays a;
#define FWMAV_X(name, width, unit, doc) a.name = kernel_array<double>(arrays, #name, n, width, false);
    FWMAV_AVERAGED_PARAMS(FWMAV_X)
    FWMAV_AVERAGED_INPUTS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) a.name = kernel_array<double>(arrays, #name, n, width, true);
    FWMAV_AVERAGED_STATE(FWMAV_X)
#undef FWMAV_X
    if (!arrays.contains("contacts")) throw py::key_error("averaged_step: array 'contacts' is missing");
    py::array c = arrays["contacts"].cast<py::array>();
    if (c.ndim() != 3 || c.shape(0) != n || c.shape(2) != 3 || c.shape(1) < 1)
      throw py::value_error("averaged_step: array 'contacts': expected shape (" + std::to_string(n) + ", C >= 1, 3)");
    a.n_contacts = static_cast<int>(c.shape(1));
    a.contacts = kernel_array<double>(arrays, "contacts", n, 3 * a.n_contacts, false);
    a.events = kernel_array<std::int64_t>(arrays, "events", n, 1, true);
    a.active = kernel_array<std::int64_t>(arrays, "active", n, 1, true);
    const py::ssize_t n_at = at.size();
    py::array_t<double> snap({n_at, n, (py::ssize_t)Engine::kSnapWidth});
    {
      py::gil_scoped_release nogil;
      averaged_step(static_cast<int>(n), a, k, dt, n_sub, at.data(), static_cast<int>(n_at), snap.mutable_data(), threads);
    }
    return snap;
  }, py::arg("arrays"), py::arg("k"), py::arg("dt"), py::arg("n_sub"), py::arg("at"), py::arg("threads") = 0,
     "One control period of N averaged-fidelity vehicles in place (cpp/include/fwmav/averaged.hpp): arrays holds "
     "every AVERAGED_FIELDS entry as a C-contiguous float64 (N, width) array, 'contacts' (N, C, 3) float64, "
     "'events' and 'active' (N,) int64; k substeps of dt as n_sub equal steps; returns the snapshots after "
     "each substep count in `at`, (len(at), N, SNAP_WIDTH)");

  using carray = py::array_t<double, py::array::c_style | py::array::forcecast>;
  m.def("invert_wrench", [](carray coef, carray target, carray points_vpp, carray points_vb, double ext_vpp, double ext_vb,
                            carray v_trim, int iterations, int group_size) {
    const py::ssize_t n = target.ndim() == 2 ? target.shape(0) : -1;
    auto need = [&](const carray& a, const char* name, py::ssize_t size, const char* shape) {
      if (a.size() != size || n < 0)
        throw py::value_error(std::string("invert_wrench: ") + name + ": expected shape " + shape + " with N = " +
                              std::to_string(n < 0 ? 0 : n) + " agents, got " + std::to_string(a.size()) + " elements");
    };
    need(target, "target", 3 * n, "(N, 3)");
    need(coef, "coef", 36 * n, "(N, 2, 3, 6)");
    const py::ssize_t P = points_vpp.ndim() == 3 ? points_vpp.shape(2) : 0;
    if (P < 1) throw py::value_error("invert_wrench: points_vpp: expected shape (N, 2, P) with P >= 1 grid points");
    need(points_vpp, "points_vpp", 2 * n * P, "(N, 2, P)");
    need(points_vb, "points_vb", 2 * n * P, "(N, 2, P)");
    need(v_trim, "v_trim", 2 * n, "(N, 2)");
    if (iterations < 0) throw py::value_error("invert_wrench: iterations must be >= 0");
    py::array_t<double> x({n, (py::ssize_t)3}), ach({n, (py::ssize_t)3});
    py::array_t<bool> outside(n), saturated(n);
    InversionOut out{x.mutable_data(), ach.mutable_data(), reinterpret_cast<unsigned char*>(outside.mutable_data()),
                     reinterpret_cast<unsigned char*>(saturated.mutable_data())};
    {
      py::gil_scoped_release nogil;
      invert_wrench((int)n, coef.data(), target.data(), points_vpp.data(), points_vb.data(), (int)P, ext_vpp, ext_vb, v_trim.data(),
                    iterations, group_size, out);
    }
    return py::make_tuple(x, ach, outside, saturated);
  }, py::arg("coef"), py::arg("target"), py::arg("points_vpp"), py::arg("points_vb"), py::arg("extrapolate_vpp"),
     py::arg("extrapolate_vb"), py::arg("v_trim"), py::arg("iterations"), py::arg("group_size") = 0,
     "Calibration.invert's commands: (x (N, 3) = (V_pp,L, V_pp,R, V_b) [V], achieved wrench (N, 3), outside (N,), "
     "saturated (N,)) for the target wrench (N, 3) [N, N m, N m] on the calibrated surfaces coef (N, 2, 3, 6) "
     "inside the box of the calibration grid points_vpp, points_vb (N, 2, P) widened by the extrapolation [V], by "
     "projected Newton steps from the trim (cpp/include/fwmav/inversion.hpp); group_size: agents per group with "
     "its own early exit (0: one group)");

  using iarray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
  using barray = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>;
  m.def("nearest_in_groups", [](carray query, carray points, iarray start, int count, int k, std::optional<iarray> self,
                                std::optional<barray> point_ok, std::optional<barray> prefer, std::optional<iarray> limit) {
    const py::ssize_t R = query.size() / 3, P = points.size() / 3;
    auto fail = [](const std::string& what) { throw py::value_error("nearest_in_groups: " + what); };
    if (query.size() != 3 * R || points.size() != 3 * P) fail("query and points: expected (rows, 3) arrays");
    if (start.size() != R) fail("start: expected one group start per query row");
    if (count < 0 || k < 0) fail("count and k must be >= 0");
    const std::int64_t* st = start.data();
    for (py::ssize_t r = 0; r < R; ++r)
      if (st[r] < 0 || st[r] + count > P) fail("start[" + std::to_string(r) + "] + count exceeds the points");
    if (self && self->size() != R) fail("self: expected one entry per query row");
    if (point_ok && point_ok->size() != P) fail("point_ok: expected one flag per point");
    if (prefer && prefer->size() != R * count) fail("prefer: expected (rows, count) flags");
    if (limit && limit->size() != R) fail("limit: expected one entry per query row");
    py::array_t<std::int64_t> idx({R, (py::ssize_t)k});
    {
      py::gil_scoped_release nogil;
      nearest_in_groups((int)R, query.data(), points.data(), st, count, self ? self->data() : nullptr,
                        point_ok ? point_ok->data() : nullptr, prefer ? prefer->data() : nullptr,
                        limit ? limit->data() : nullptr, k, idx.mutable_data());
    }
    return idx;
  }, py::arg("query"), py::arg("points"), py::arg("start"), py::arg("count"), py::arg("k"), py::arg("self") = py::none(),
     py::arg("point_ok") = py::none(), py::arg("prefer") = py::none(), py::arg("limit") = py::none(),
     "(rows, k) int64: per query row (rows, 3) [m], the k nearest of the points start[r] .. start[r] + count - 1 "
     "(indices 0..count-1 within the group, -1 padding), without self[r] and points whose point_ok is 0, "
     "preferred (prefer (rows, count)) first, then by distance, then by index; at most limit[r] "
     "(cpp/include/fwmav/neighbours.hpp)");

  m.def("useful_flowers", [](std::optional<iarray> idx, iarray fbase, int n_flowers, carray load, barray load_mixed,
                             iarray load_source, barray latched, iarray dwell_flower, barray room, iarray species,
                             barray pollinated, carray pollen) {
    auto fail = [](const std::string& what) { throw py::value_error("useful_flowers: " + what); };
    const py::ssize_t R = fbase.size(), F = species.size();
    const py::ssize_t S = R ? load.size() / R : 0;
    const py::ssize_t K = idx ? (R ? idx->size() / R : 0) : n_flowers;
    if (idx && idx->size() != R * K) fail("idx: expected (rows, K)");
    if (load.size() != R * S || load_mixed.size() != R * S || load_source.size() != R * S)
      fail("load, load_mixed, load_source: expected (rows, species)");
    if (latched.size() != R || dwell_flower.size() != R || room.size() != R) fail("latched, dwell_flower, room: one per row");
    if (pollinated.size() != F || pollen.size() != F) fail("species, pollinated, pollen: one per flower");
    const std::int64_t* ix = idx ? idx->data() : nullptr;
    for (py::ssize_t r = 0; r < R; ++r) {
      for (py::ssize_t c = 0; c < K; ++c) {
        const std::int64_t fi = ix ? ix[r * K + c] : c;
        const std::int64_t fg = fbase.data()[r] + fi;
        if (fi < 0 || fi >= n_flowers || fg < 0 || fg >= F) fail("a flower index outside the row's copy");
      }
    }
    for (py::ssize_t f = 0; f < F; ++f)
      if (species.data()[f] < 0 || species.data()[f] >= S) fail("species outside 0..S-1");
    static_assert(sizeof(bool) == 1, "bool flags read as bytes");
    py::array_t<bool> out({R, K});
    {
      py::gil_scoped_release nogil;
      auto u8 = [](const barray& a) { return a.data(); };
      useful_flowers((int)R, (int)K, (int)S, ix, fbase.data(), load.data(), u8(load_mixed), load_source.data(),
                     u8(latched), dwell_flower.data(), u8(room), species.data(), u8(pollinated), pollen.data(),
                     reinterpret_cast<std::uint8_t*>(out.mutable_data()));
    }
    return out;
  }, py::arg("idx"), py::arg("fbase"), py::arg("n_flowers"), py::arg("load"), py::arg("load_mixed"),
     py::arg("load_source"), py::arg("latched"), py::arg("dwell_flower"), py::arg("room"), py::arg("species"),
     py::arg("pollinated"), py::arg("pollen"),
     "(rows, K) bool: TaskModel.useful_flowers for the flowers idx (rows, K) of each row's copy (None: all "
     "n_flowers of them) (cpp/include/fwmav/neighbours.hpp)");

  m.def("nearest_useful_distance", [](carray pos, carray points, iarray fbase, int count, barray useful) {
    auto fail = [](const std::string& what) { throw py::value_error("nearest_useful_distance: " + what); };
    const py::ssize_t R = fbase.size(), P = points.size() / 3;
    if (pos.size() != 3 * R || points.size() != 3 * P) fail("expected pos (rows, 3), points (P, 3), fbase (rows,)");
    if (count < 0 || useful.size() != R * count) fail("useful: expected (rows, count) flags");
    for (py::ssize_t r = 0; r < R; ++r)
      if (fbase.data()[r] < 0 || fbase.data()[r] + count > P) fail("fbase[" + std::to_string(r) + "] + count exceeds the points");
    py::array_t<double> out(R);
    {
      py::gil_scoped_release nogil;
      nearest_useful_distance((int)R, pos.data(), points.data(), fbase.data(), count, useful.data(), out.mutable_data());
    }
    return out;
  }, py::arg("pos"), py::arg("points"), py::arg("fbase"), py::arg("count"), py::arg("useful"),
     "(rows,) [m]: distance from each row of pos (rows, 3) to the nearest point fbase[r] + j with useful[r, j] "
     "(useful (rows, count)), NaN where none (cpp/include/fwmav/neighbours.hpp)");

  {
    py::tuple names(kPidGains);
    for (int k = 0; k < kPidGains; ++k) names[k] = kPidGainNames[k];
    m.attr("PID_GAINS") = names;
  }
  m.def("pid_loops", [](carray setpoint, carray sp_vel, carray pos, carray vel, carray euler, carray euler_rate,
                        carray att_offset, carray dt, carray mass, carray gains, carray int_xy, carray int_att,
                        carray int_z, double gravity) {
    const py::ssize_t n = dt.size();
    auto fail = [](const std::string& what) { throw py::value_error("pid_loops: " + what); };
    for (const carray* a : {&setpoint, &sp_vel, &pos, &vel, &euler, &euler_rate})
      if (a->size() != 3 * n) fail("setpoint, sp_vel, pos, vel, euler, euler_rate: expected (n, 3) for n = dt.size");
    if (att_offset.size() != 2 * n || int_xy.size() != 2 * n || int_att.size() != 2 * n)
      fail("att_offset, int_xy, int_att: expected (n, 2)");
    if (mass.size() != n || int_z.size() != n) fail("mass, int_z: expected (n,)");
    if (gains.size() != kPidGains * n) fail("gains: expected (" + std::to_string(kPidGains) + ", n) in PID_GAINS order");
    py::array_t<double> F_z(n), tau_x(n), tau_y(n), ixy({n, (py::ssize_t)2}), iatt({n, (py::ssize_t)2}), iz(n);
    std::copy(int_xy.data(), int_xy.data() + 2 * n, ixy.mutable_data());
    std::copy(int_att.data(), int_att.data() + 2 * n, iatt.mutable_data());
    std::copy(int_z.data(), int_z.data() + n, iz.mutable_data());
    {
      py::gil_scoped_release nogil;
      pid_loops((int)n, setpoint.data(), sp_vel.data(), pos.data(), vel.data(), euler.data(), euler_rate.data(),
                att_offset.data(), dt.data(), mass.data(), gains.data(), ixy.mutable_data(), iatt.mutable_data(),
                iz.mutable_data(), F_z.mutable_data(), tau_x.mutable_data(), tau_y.mutable_data(), gravity);
    }
    return py::make_tuple(F_z, tau_x, tau_y, ixy, iatt, iz);
  }, py::arg("setpoint"), py::arg("sp_vel"), py::arg("pos"), py::arg("vel"), py::arg("euler"), py::arg("euler_rate"),
     py::arg("att_offset"), py::arg("dt"), py::arg("mass"), py::arg("gains"), py::arg("int_xy"), py::arg("int_att"),
     py::arg("int_z"), py::arg("gravity"),
     "(F_z (n,) [N], tau_x, tau_y (n,) [N m], int_xy (n, 2), int_att (n, 2), int_z (n,)): the controller's PID loops "
     "for n agents (Controller.update; gains (21, n) in PID_GAINS order; gravity [m/s^2]), the integrators advanced "
     "(cpp/include/fwmav/pid.hpp)");

  m.def("flowers_at", [](carray pos, std::optional<barray> mask, carray flower_pos, carray radius, iarray fbase, int count,
                         iarray x_order, carray x_sorted, double cut, double hover, double vertical_tolerance) {
    auto fail = [](const std::string& what) { throw py::value_error("flowers_at: " + what); };
    const py::ssize_t R = fbase.size(), F = radius.size();
    if (pos.size() != 3 * R) fail("expected pos (rows, 3) and fbase (rows,)");
    if (flower_pos.size() != 3 * F || x_order.size() != F || x_sorted.size() != F)
      fail("expected flower_pos (flowers, 3), radius, x_order and x_sorted (flowers,)");
    if (mask && mask->size() != R) fail("mask: expected one flag per row");
    if (count < 0 || !(cut >= 0)) fail("count and cut must be >= 0");
    for (py::ssize_t r = 0; r < R; ++r)
      if (fbase.data()[r] < 0 || fbase.data()[r] + count > F) fail("fbase[" + std::to_string(r) + "] + count exceeds the flowers");
    for (py::ssize_t i = 0; i < F; ++i)
      if (x_order.data()[i] < 0 || x_order.data()[i] >= count) fail("x_order: expected indices 0..count-1 within each copy");
    py::array_t<std::int64_t> at(R);
    {
      py::gil_scoped_release nogil;
      flowers_at((int)R, pos.data(), mask ? mask->data() : nullptr, flower_pos.data(), radius.data(), fbase.data(), count,
                 x_order.data(), x_sorted.data(), cut, hover, vertical_tolerance, at.mutable_data());
    }
    return at;
  }, py::arg("pos"), py::arg("mask"), py::arg("flower_pos"), py::arg("radius"), py::arg("fbase"), py::arg("count"),
     py::arg("x_order"), py::arg("x_sorted"), py::arg("cut"), py::arg("hover"), py::arg("vertical_tolerance"),
     "(rows,) int64: per vehicle row (pos (rows, 3) [m]; mask (rows,) or None), the flower of its copy (fbase[r] .. "
     "fbase[r] + count - 1 of flower_pos (F, 3) [m], radius (F,) [m]) nearest horizontally whose visit zone holds "
     "it (index within the copy), -1 for none; x_order, x_sorted: each copy's flowers sorted by x, cut >= every radius "
     "[m] (cpp/include/fwmav/neighbours.hpp)");

  m.def("flower_rows", [](iarray idx, iarray fbase, carray visit_points, carray pos, barray pollinated, carray pollen,
                          carray capacity, barray useful, iarray species, int n_species, int slots) {
    auto fail = [](const std::string& what) { throw py::value_error("flower_rows: " + what); };
    const py::ssize_t R = fbase.size(), F = species.size();
    const py::ssize_t k = R ? idx.size() / R : 0;
    if (idx.size() != R * k || useful.size() != R * k) fail("expected idx and useful (rows, k), fbase (rows,)");
    if (pos.size() != 3 * R || visit_points.size() != 3 * F) fail("expected pos (rows, 3) and visit_points (flowers, 3)");
    if (pollinated.size() != F || pollen.size() != F || capacity.size() != F) fail("pollinated, pollen, capacity: one per flower");
    if (slots < k || n_species < 0) fail("slots must be >= k and n_species >= 0");
    for (py::ssize_t i = 0; i < R * k; ++i) {
      const std::int64_t g = fbase.data()[i / k] + idx.data()[i];
      if (idx.data()[i] < 0 || g < 0 || g >= F) fail("a flower index outside the flowers");
    }
    for (py::ssize_t f = 0; f < F; ++f)
      if (species.data()[f] < 0 || species.data()[f] >= n_species) fail("species outside 0..n_species-1");
    py::array_t<double> out({R, (py::ssize_t)slots, (py::ssize_t)(7 + n_species)});
    std::fill(out.mutable_data(), out.mutable_data() + out.size(), 0.0);
    {
      py::gil_scoped_release nogil;
      flower_rows((int)R, (int)k, slots, n_species, idx.data(), fbase.data(), visit_points.data(), pos.data(),
                  pollinated.data(), pollen.data(), capacity.data(), useful.data(), species.data(), out.mutable_data());
    }
    return out;
  }, py::arg("idx"), py::arg("fbase"), py::arg("visit_points"), py::arg("pos"), py::arg("pollinated"), py::arg("pollen"),
     py::arg("capacity"), py::arg("useful"), py::arg("species"), py::arg("n_species"), py::arg("slots"),
     "(rows, slots, 7 + n_species): the observations' flower rows of the flowers idx (rows, k) of each row's copy "
     "(cpp/include/fwmav/neighbours.hpp)");

  m.def("neighbour_rows", [](iarray nb, iarray start, carray pos, carray vel, int slots) {
    auto fail = [](const std::string& what) { throw py::value_error("neighbour_rows: " + what); };
    const py::ssize_t R = start.size();
    const py::ssize_t k = R ? nb.size() / R : 0;
    if (nb.size() != R * k || pos.size() != 3 * R || vel.size() != 3 * R) fail("expected nb (rows, k), start (rows,), pos and vel (rows, 3)");
    if (slots < k) fail("slots must be >= k");
    for (py::ssize_t i = 0; i < R * k; ++i) {
      const std::int64_t j = nb.data()[i], g = start.data()[i / k] + j;
      if (j >= 0 && (g < 0 || g >= R)) fail("a neighbour outside the rows");
    }
    py::array_t<double> out({R, (py::ssize_t)slots, (py::ssize_t)7});
    std::fill(out.mutable_data(), out.mutable_data() + out.size(), 0.0);
    {
      py::gil_scoped_release nogil;
      neighbour_rows((int)R, (int)k, slots, nb.data(), start.data(), pos.data(), vel.data(), out.mutable_data());
    }
    return out;
  }, py::arg("nb"), py::arg("start"), py::arg("pos"), py::arg("vel"), py::arg("slots"),
     "(rows, slots, 7): the observations' vehicle rows of the neighbours nb (rows, k; -1 none) of each row, "
     "start[r] + nb the rows of pos (rows, 3) [m] and vel (rows, 3) [m/s] (cpp/include/fwmav/neighbours.hpp)");

  m.def("close_pairs", [](carray points, iarray group, double r2) {
    const py::ssize_t n = group.size();
    if (points.size() != 3 * n) throw py::value_error("close_pairs: expected points (n, 3) and group (n,)");
    for (py::ssize_t i = 1; i < n; ++i)
      if (group.data()[i] < group.data()[i - 1]) throw py::value_error("close_pairs: group must be ascending");
    std::vector<std::int64_t> flat;
    {
      py::gil_scoped_release nogil;
      flat = close_pairs((int)n, points.data(), group.data(), r2);
    }
    py::array_t<std::int64_t> out({(py::ssize_t)(flat.size() / 2), (py::ssize_t)2});
    std::copy(flat.begin(), flat.end(), out.mutable_data());
    return out;
  }, py::arg("points"), py::arg("group"), py::arg("r2"),
     "(pairs, 2) int64: rows a < b of points (n, 3) [m] in the same group (group (n,) ascending) at squared "
     "distance <= r2 [m^2], in row order (cpp/include/fwmav/neighbours.hpp)");

  m.def("noisy_euler", [](carray quat, carray rot) {
    const py::ssize_t n = quat.size() / 4;
    if (quat.size() != 4 * n || rot.size() != 3 * n)
      throw py::value_error("noisy_euler: expected quat (n, 4) and rot (n, 3) for the same n rows");
    py::array_t<double> e({n, (py::ssize_t)3});
    {
      py::gil_scoped_release nogil;
      noisy_euler((int)n, quat.data(), rot.data(), e.mutable_data());
    }
    return e;
  }, py::arg("quat"), py::arg("rot"),
     "(n, 3) roll, pitch, yaw [rad] (Z-Y-X) of the attitudes quat (n, 4) rotated by the body-frame rotation "
     "vectors rot (n, 3) [rad] (cpp/include/fwmav/mocap.hpp)");

  m.def("mocap_fit", [](carray times, iarray count, carray pos, carray eul, carray t, double latency,
                        double fit_window, double keep) {
    auto fail = [](const std::string& what) { throw py::value_error("mocap_fit: " + what); };
    const py::ssize_t E = count.size();
    if (E < 1 || times.ndim() != 2 || times.shape(0) != E) fail("times: expected (E, K), one row per entry of count");
    const py::ssize_t K = times.shape(1);
    if (K < 1 || pos.ndim() != 4 || pos.shape(0) != K || pos.shape(1) != E || pos.shape(3) != 3)
      fail("pos: expected (K, E, N, 3) for times (E, K)");
    const py::ssize_t N = pos.shape(2);
    if (eul.ndim() != 4 || eul.shape(0) != K || eul.shape(1) != E || eul.shape(2) != N || eul.shape(3) != 3)
      fail("eul: expected the shape of pos");
    if (t.size() != E) fail("t: expected one time per copy");
    for (py::ssize_t e = 0; e < E; ++e)
      if (count.data()[e] < 0) fail("count must be >= 0");
    py::array_t<double> p0({E * N, (py::ssize_t)3}), vp({E * N, (py::ssize_t)3}), e0({E * N, (py::ssize_t)3}),
        ve({E * N, (py::ssize_t)3}), t_new(E);
    py::array_t<bool> valid(E);
    static_assert(sizeof(bool) == 1, "bool flags written as bytes");
    {
      py::gil_scoped_release nogil;
      mocap_fit((int)E, (int)N, (int)K, times.data(), count.data(), pos.data(), eul.data(), t.data(), latency,
                fit_window, keep, p0.mutable_data(), vp.mutable_data(), e0.mutable_data(), ve.mutable_data(),
                t_new.mutable_data(), reinterpret_cast<std::uint8_t*>(valid.mutable_data()));
    }
    return py::make_tuple(p0, vp, e0, ve, t_new, valid);
  }, py::arg("times"), py::arg("count"), py::arg("pos"), py::arg("eul"), py::arg("t"), py::arg("latency"),
     py::arg("fit_window"), py::arg("keep"),
     "(p0, vp, e0, ve (E N, 3), t_new (E,), valid (E,) bool): the mocap estimator's fit of E copies' frame rings "
     "(times (E, K) [s] by slot, count (E,) frames stored, pos and eul (K, E, N, 3) by slot) at times t (E,) [s], "
     "bit for bit as sensing.Sensors.read (cpp/include/fwmav/mocap.hpp)");

  m.def("turbulence", [](iarray rows, carray pos, carray t, carray steady, carray k, carray a, carray w, carray phase,
                         carray t_scale) {
    const py::ssize_t E = rows.size(), M = E ? w.size() / E : 0;
    auto fail = [](const std::string& what) { throw py::value_error("turbulence: " + what); };
    py::ssize_t R = 0;
    for (py::ssize_t e = 0; e < E; ++e) {
      if (rows.data()[e] < 0) fail("rows must be >= 0");
      R += rows.data()[e];
    }
    if (pos.size() != 3 * R) fail("pos: expected (sum(rows), 3)");
    if (t.size() != E || t_scale.size() != E || steady.size() != 3 * E) fail("t, t_scale, steady: one per field");
    if (w.size() != E * M || phase.size() != E * M || k.size() != 3 * E * M || a.size() != 3 * E * M)
      fail("k, a (E, M, 3), w, phase (E, M): the same M modes per field");
    py::array_t<double> out({R, (py::ssize_t)3});
    {
      py::gil_scoped_release nogil;
      turbulence((int)E, rows.data(), (int)M, pos.data(), t.data(), steady.data(), k.data(), a.data(), w.data(),
                 phase.data(), t_scale.data(), out.mutable_data());
    }
    return out;
  }, py::arg("rows"), py::arg("pos"), py::arg("t"), py::arg("steady"), py::arg("k"), py::arg("a"), py::arg("w"),
     py::arg("phase"), py::arg("t_scale"),
     "(sum(rows), 3) [m/s] turbulence of E fields of M modes at their rows of pos [m] and times t (E,) [s] "
     "(cpp/include/fwmav/turbulence.hpp)");

  m.def("lift_coefficient", &lift_coefficient, py::arg("alpha_rad"), "C_L of Dickinson et al. 1999 (eq. 2.8)");
  m.def("drag_coefficient", &drag_coefficient, py::arg("alpha_rad"), "C_D of Dickinson et al. 1999 (eq. 2.8)");
  m.def("rotational_coefficient", &rotational_coefficient, py::arg("x0_hat"), "C_rot = pi (0.75 - x0_hat) (eq. 2.10)");
  m.def("thermal_time_to_case_temp", &thermal_time_to_case_temp, py::arg("params"),
        py::arg("current_rms"), py::arg("speed_rpm"), py::arg("T_stop"), py::arg("t_end"), py::arg("dt"),
        "Time [s] for the case to reach T_stop at a constant RMS current [A] and speed [rpm], or -1");
  m.def("thermal_rates", [](const VehicleParams& p, double I, double rpm, double Tw, double Tc) {
    double a, b; thermal_rates(p, I, rpm, Tw, Tc, a, b); return py::make_tuple(a, b); },
    py::arg("params"), py::arg("current"), py::arg("speed_rpm"), py::arg("T_w"), py::arg("T_c"),
    "(dT_w/dt, dT_c/dt) [K/s] of one motor's thermal nodes (eq. 3.3-3.5)");
  m.def("derivative", [](const VehicleParams& p, py::dict drive, double t, py::array_t<double> x,
                         py::array_t<double> trev) {
    if (x.size() != sx::kN) throw py::value_error("x must have N_STATE entries");
    Drive d;
    if (drive.contains("raw")) d.mode = drive_mode(py::int_(drive["raw"]), "derivative");
    auto arr2 = [&](const char* k, double* dst) {
      if (drive.contains(k)) { auto v = drive[k].cast<std::vector<double>>(); dst[0] = v.at(0); dst[1] = v.at(1); } };
    arr2("vpp", d.vpp); arr2("vb", d.vb); arr2("freq", d.freq); arr2("phase", d.phase); arr2("v_raw", d.v_raw);
    if (drive.contains("wind")) { auto v = drive["wind"].cast<std::vector<double>>(); for (int j = 0; j < 3; ++j) d.wind[j] = v.at(j); }
    py::array_t<double> dx(sx::kN);
    Outputs o;
    derivative(p, d, t, x.data(), trev.data(), dx.mutable_data(), o);
    py::dict out;
    out["lc_force"] = std::vector<double>(o.lc_force, o.lc_force + 3);
    out["lc_torque"] = std::vector<double>(o.lc_torque, o.lc_torque + 3);
    out["wing_force"] = std::vector<double>(o.wing_force, o.wing_force + 6);
    out["current"] = std::vector<double>(o.current, o.current + 2);
    out["voltage"] = std::vector<double>(o.voltage, o.voltage + 2);
    out["p_aero"] = o.p_aero;
    out["motor_torque"] = std::vector<double>(o.motor_torque, o.motor_torque + 2);
    out["p_elec"] = std::vector<double>(o.p_elec, o.p_elec + 2);
    out["stopper"] = o.stopper;
    out["contact"] = o.contact;
    return py::make_tuple(dx, out);
  }, py::arg("params"), py::arg("drive"), py::arg("t"), py::arg("x"), py::arg("wake_t_rev"),
     "Single state derivative (for tests against the NumPy reference): returns (dx, outputs dict). "
     "drive: dict with optional raw (DriveMode or its int), vpp, vb, freq, phase, v_raw (2 each), wind (3).");

  py::class_<Engine> engine(m, "Engine");
  engine
      .def(py::init<std::vector<VehicleParams>, double>(), py::arg("params"), py::arg("dt"))
      .def_property_readonly("n", &Engine::size)
      .def_property("dt", &Engine::dt, &Engine::set_dt)
      .def_property("lanes", &Engine::lanes, &Engine::set_lanes,
                    "vehicles integrated together in SIMD lanes: 1 or Engine.max_lanes (a speed setting; "
                    "the trajectories do not depend on it)")
      .def_property_readonly_static("max_lanes", [](py::object) { return Engine::max_lanes(); })
      .def("step", [](Engine& e, int k, int threads) {
             py::gil_scoped_release nogil;
             e.step(k, threads);
           }, py::arg("k"), py::arg("threads") = 0)
      .def("step_sampled", [](Engine& e, int k, std::vector<int> at, int threads) {
             py::array_t<double> snap({(py::ssize_t)at.size(), (py::ssize_t)e.size(), (py::ssize_t)Engine::kSnapWidth});
             double* buf = snap.mutable_data();
             {
               py::gil_scoped_release nogil;
               e.step_sampled(k, at, threads, buf);
             }
             return snap;
           }, py::arg("k"), py::arg("at"), py::arg("threads") = 0,
           "step(k) with a snapshot (time, pos, quat, omega, theta, phi, T_case, current; SNAP_FIELDS) "
           "of every vehicle after each substep count in `at`: returns (len(at), N, SNAP_WIDTH)")
      .def("compute_outputs", [](Engine& e, int threads) {
             py::gil_scoped_release nogil;
             e.compute_outputs(threads);
           }, py::arg("threads") = 0)
      .def("reset_accumulators", &Engine::reset_accumulators)
      .def("reset_vehicle", [](Engine& e, int i, std::array<double, 3> p) { e.reset_vehicle(i, p.data()); },
           py::arg("i"), py::arg("pos"), "vehicle i to rest, upright at pos [m], wings at zero, motors at ambient")
      .def("energy", &Engine::energy, py::arg("i"), "mechanical energy of vehicle i [J]")
      .def("params", &Engine::params, py::return_value_policy::copy, py::arg("i"), "a copy of vehicle i's parameters")
      .def("set_params", &Engine::set_params, py::arg("i"), py::arg("params"))
      .def("set_drive", [](Engine& e, int i, int raw, std::array<double, 2> vpp, std::array<double, 2> vb,
                           std::array<double, 2> freq, std::array<double, 2> phase,
                           std::array<double, 2> v_raw, std::array<double, 3> wind) {
             if (i < 0 || i >= e.size()) throw py::index_error("vehicle index out of range");
             Drive& d = e.drive(i);
             d.mode = drive_mode(raw, "set_drive");
             for (int m = 0; m < 2; ++m) { d.vpp[m] = vpp[m]; d.vb[m] = vb[m]; d.freq[m] = freq[m]; d.phase[m] = phase[m]; d.v_raw[m] = v_raw[m]; }
             for (int j = 0; j < 3; ++j) d.wind[j] = wind[j];
           }, py::arg("i"), py::arg("raw"), py::arg("vpp"), py::arg("vb"), py::arg("freq"), py::arg("phase"),
           py::arg("v_raw"), py::arg("wind"), "drive of vehicle i; raw: DriveMode code (0 sine, 1 volts, 2 current loop)")
      .def("set_drive_all", [](Engine& e, py::array_t<int, py::array::c_style> raw,
                               py::array_t<double, py::array::c_style> vpp, py::array_t<double, py::array::c_style> vb,
                               py::array_t<double, py::array::c_style> freq, py::array_t<double, py::array::c_style> phase,
                               py::array_t<double, py::array::c_style> v_raw, py::array_t<double, py::array::c_style> wind) {
             const py::ssize_t n = e.size();
             if (raw.size() != n || vpp.size() != 2 * n || vb.size() != 2 * n || freq.size() != 2 * n ||
                 phase.size() != 2 * n || v_raw.size() != 2 * n || wind.size() != 3 * n)
               throw py::value_error("set_drive_all: arrays must be (N,), (N,2) x5 and (N,3)");
             const int* r = raw.data();
             const double *a = vpp.data(), *b = vb.data(), *f = freq.data(), *ph = phase.data(), *vr = v_raw.data(), *w = wind.data();
             std::vector<DriveMode> modes((size_t)n);
             for (py::ssize_t i = 0; i < n; ++i) modes[(size_t)i] = drive_mode(r[i], "set_drive_all: raw");
             for (py::ssize_t i = 0; i < n; ++i) {
               Drive& d = e.drive((int)i);
               d.mode = modes[(size_t)i];
               for (int m = 0; m < 2; ++m) { d.vpp[m] = a[2 * i + m]; d.vb[m] = b[2 * i + m]; d.freq[m] = f[2 * i + m]; d.phase[m] = ph[2 * i + m]; d.v_raw[m] = vr[2 * i + m]; }
               for (int j = 0; j < 3; ++j) d.wind[j] = w[3 * i + j];
             }
           }, py::arg("raw"), py::arg("vpp"), py::arg("vb"), py::arg("freq"), py::arg("phase"), py::arg("v_raw"),
           py::arg("wind"), "drive of every vehicle: raw (N,) DriveMode codes, vpp/vb/freq/phase/v_raw (N,2), wind (N,3)");
  // zero-copy numpy views of every per-vehicle buffer (fields.hpp tables): (N,) or (N, width)
#define FWMAV_VIEW(name, k, doc) \
  engine.def_property_readonly(#name, [](py::object self) { \
    Engine& e = self.cast<Engine&>(); return view(self, e.name, e.size(), k); }, doc);
#define FWMAV_X(offset, name, width, unit, doc) FWMAV_VIEW(name, width, doc " [" unit "]")
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) FWMAV_VIEW(name, width, doc " [" unit "]")
  FWMAV_ENGINE_BUFFERS(FWMAV_X)
  FWMAV_OUTPUT_BUFFERS(FWMAV_X)
  FWMAV_ACCUMULATOR_BUFFERS(FWMAV_X)
#undef FWMAV_X
  FWMAV_VIEW(events, 1, "event bits per vehicle (EVENT_BITS)")
  FWMAV_VIEW(active, 1, "1 while integrated, 0 once diverged")
#undef FWMAV_VIEW
}
