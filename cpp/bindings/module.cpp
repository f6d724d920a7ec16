// The only place that knows about Python: exposes the engine's buffers as numpy views (no copies),
// releases the GIL while stepping.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "fwmav/aero.hpp"
#include "fwmav/dynamics.hpp"
#include "fwmav/engine.hpp"
#include "fwmav/thermal.hpp"

namespace py = pybind11;
using namespace fwmav;

namespace {

template <class T>
py::array view(py::object owner, std::vector<T>& v, py::ssize_t n, py::ssize_t k) {
  if (k == 1) return py::array_t<T>({n}, {(py::ssize_t)sizeof(T)}, v.data(), owner);
  return py::array_t<T>({n, k}, {(py::ssize_t)(k * sizeof(T)), (py::ssize_t)sizeof(T)}, v.data(), owner);
}

#define FWMAV_VIEW(name, k) \
  .def_property_readonly(#name, [](py::object self) { \
    Engine& e = self.cast<Engine&>(); return view(self, e.name, e.size(), k); })

}  // namespace

PYBIND11_MODULE(_engine, m) {
  m.doc() = "fwmav-swarm batched C++ engine (thin bindings; see fwmav_swarm.swarm for the API)";

  py::class_<VehicleParams> vp(m, "VehicleParams");
  vp.def(py::init<>())
#define RW(f) .def_readwrite(#f, &VehicleParams::f)
      RW(mode) RW(wing_model) RW(aero_on) RW(motor_connected) RW(gravity_on) RW(stoppers_on)
      RW(rho) RW(g) RW(T_amb) RW(body_mass) RW(body_com) RW(body_inertia) RW(hinge) RW(n_strips)
      RW(strip_r) RW(strip_chord) RW(strip_dr) RW(x0_hat) RW(cop_hat) RW(wing_mass) RW(wing_com)
      RW(wing_inertia) RW(hub_inertia) RW(proof_mass_inertia) RW(pitch_inertia) RW(gear_ratio)
      RW(gear_eff) RW(k_a) RW(R0) RW(T0) RW(J_m) RW(b_m) RW(K_s) RW(V_supply) RW(cl_kp) RW(cl_ki) RW(K_w) RW(b_w)
      RW(phi_stop) RW(k_stop) RW(e_stop) RW(C1) RW(C23) RW(C23_heatsink) RW(R12_0) RW(R12_min)
      RW(R4) RW(R_fin) RW(heatsink) RW(omega_filter_tau) RW(case_limit_c) RW(winding_limit_c)
      RW(n_damper_plates) RW(damper_center) RW(damper_normal) RW(damper_area) RW(damper_cd)
      RW(n_contacts) RW(contact_points) RW(ground_k) RW(ground_c) RW(ground_mu) RW(crash_speed)
      RW(pk_freq) RW(pk_theta_amp) RW(pk_theta_mean) RW(pk_phi_amp) RW(pk_phi_sharpness)
#undef RW
      .def_property("effects_on", [](const VehicleParams& p) { return p.effects.on; },
                    [](VehicleParams& p, const std::array<int, kNumEffects>& v) { p.effects.on = v; })
      .def_property("effects_p0", [](const VehicleParams& p) { return p.effects.p0; },
                    [](VehicleParams& p, const std::array<double, kNumEffects>& v) { p.effects.p0 = v; })
      .def_property("effects_p1", [](const VehicleParams& p) { return p.effects.p1; },
                    [](VehicleParams& p, const std::array<double, kNumEffects>& v) { p.effects.p1 = v; });

  m.attr("N_STATE") = sx::kN;
  m.attr("MAX_STRIPS") = kMaxStrips;
  py::dict ev;
  ev["diverged"] = (int)kEvDiverged; ev["case_limit"] = (int)kEvCaseLimit;
  ev["winding_limit"] = (int)kEvWindingLimit; ev["ground_contact"] = (int)kEvGroundContact;
  ev["landed"] = (int)kEvLanded; ev["crashed"] = (int)kEvCrashed; ev["stopper_hit"] = (int)kEvStopperHit;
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

  m.def("lift_coefficient", &lift_coefficient, py::arg("alpha_rad"));
  m.def("drag_coefficient", &drag_coefficient, py::arg("alpha_rad"));
  m.def("rotational_coefficient", &rotational_coefficient, py::arg("x0_hat"));
  m.def("thermal_time_to_case_temp", &thermal_time_to_case_temp, py::arg("params"),
        py::arg("current_rms"), py::arg("speed_rpm"), py::arg("T_stop"), py::arg("t_end"), py::arg("dt"));
  m.def("thermal_rates", [](const VehicleParams& p, double I, double rpm, double Tw, double Tc) {
    double a, b; thermal_rates(p, I, rpm, Tw, Tc, a, b); return py::make_tuple(a, b); });
  m.def("derivative", [](const VehicleParams& p, py::dict drive, double t, py::array_t<double> x,
                         py::array_t<double> trev) {
    if (x.size() != sx::kN) throw py::value_error("x must have N_STATE entries");
    Drive d;
    if (drive.contains("raw")) d.raw = drive["raw"].cast<int>();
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
  }, "Single state derivative (for tests against the NumPy reference).");

  py::class_<Engine>(m, "Engine")
      .def(py::init<std::vector<VehicleParams>, double>(), py::arg("params"), py::arg("dt"))
      .def_property_readonly("n", &Engine::size)
      .def_property("dt", &Engine::dt, &Engine::set_dt)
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
      .def("reset_vehicle", [](Engine& e, int i, std::array<double, 3> p) { e.reset_vehicle(i, p.data()); })
      .def("energy", &Engine::energy)
      .def("params", &Engine::params, py::return_value_policy::copy)
      .def("set_params", &Engine::set_params)
      .def("set_drive", [](Engine& e, int i, int raw, std::array<double, 2> vpp, std::array<double, 2> vb,
                           std::array<double, 2> freq, std::array<double, 2> phase,
                           std::array<double, 2> v_raw, std::array<double, 3> wind) {
             if (i < 0 || i >= e.size()) throw py::index_error("vehicle index out of range");
             Drive& d = e.drive(i);
             d.raw = raw;
             for (int m = 0; m < 2; ++m) { d.vpp[m] = vpp[m]; d.vb[m] = vb[m]; d.freq[m] = freq[m]; d.phase[m] = phase[m]; d.v_raw[m] = v_raw[m]; }
             for (int j = 0; j < 3; ++j) d.wind[j] = wind[j];
           })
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
             for (py::ssize_t i = 0; i < n; ++i)
               if (r[i] < 0 || r[i] > 2) throw py::value_error("set_drive_all: raw must be 0 (sine), 1 (volts) or 2 (current loop)");
             for (py::ssize_t i = 0; i < n; ++i) {
               Drive& d = e.drive((int)i);
               d.raw = r[i];
               for (int m = 0; m < 2; ++m) { d.vpp[m] = a[2 * i + m]; d.vb[m] = b[2 * i + m]; d.freq[m] = f[2 * i + m]; d.phase[m] = ph[2 * i + m]; d.v_raw[m] = vr[2 * i + m]; }
               for (int j = 0; j < 3; ++j) d.wind[j] = w[3 * i + j];
             }
           })
      FWMAV_VIEW(time, 1) FWMAV_VIEW(pos, 3) FWMAV_VIEW(quat, 4) FWMAV_VIEW(vel, 3) FWMAV_VIEW(omega, 3)
      FWMAV_VIEW(theta, 2) FWMAV_VIEW(phi, 2) FWMAV_VIEW(theta_dot, 2) FWMAV_VIEW(phi_dot, 2)
      FWMAV_VIEW(T_w, 2) FWMAV_VIEW(T_c, 2) FWMAV_VIEW(omega_eff, 2) FWMAV_VIEW(drive_phase, 2)
      FWMAV_VIEW(heave, 2) FWMAV_VIEW(heave_dot, 2) FWMAV_VIEW(wake_t_rev, 2)
      FWMAV_VIEW(events, 1) FWMAV_VIEW(active, 1)
      FWMAV_VIEW(cl_integral, 2) FWMAV_VIEW(cl_voltage, 2) FWMAV_VIEW(cl_i_ref, 2) FWMAV_VIEW(cl_i_meas, 2)
      FWMAV_VIEW(voltage, 2) FWMAV_VIEW(current, 2) FWMAV_VIEW(p_elec, 2) FWMAV_VIEW(motor_torque, 2)
      FWMAV_VIEW(p_aero, 1) FWMAV_VIEW(lc_force, 3) FWMAV_VIEW(lc_torque, 3) FWMAV_VIEW(wing_force, 6)
      FWMAV_VIEW(acc_time, 1) FWMAV_VIEW(acc_lc_force, 3) FWMAV_VIEW(acc_lc_torque, 3)
      FWMAV_VIEW(acc_wing_force, 6) FWMAV_VIEW(acc_p_elec, 2) FWMAV_VIEW(acc_current_sq, 2)
      FWMAV_VIEW(acc_abs_theta_dot, 2) FWMAV_VIEW(acc_p_aero, 1);
}
