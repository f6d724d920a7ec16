#include "fwmav/engine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace fwmav {
namespace {

void check_params(const VehicleParams& p, int i) {
  auto bad = [&](const std::string& what) {
    throw std::invalid_argument("vehicle " + std::to_string(i) + ": " + what);
  };
  if (p.n_strips < 1 || p.n_strips > kMaxStrips) bad("n_strips must be in [1, 32]");
  if ((int)p.strip_r.size() != p.n_strips || (int)p.strip_chord.size() != p.n_strips ||
      (int)p.strip_dr.size() != p.n_strips)
    bad("strip_r, strip_chord and strip_dr must each have n_strips entries");
  if (p.n_damper_plates < 0 || p.n_damper_plates > kMaxDamperPlates) bad("n_damper_plates must be in [0, 8]");
  if ((int)p.damper_center.size() != 3 * p.n_damper_plates || (int)p.damper_normal.size() != 3 * p.n_damper_plates ||
      (int)p.damper_area.size() != p.n_damper_plates)
    bad("damper arrays must match n_damper_plates");
  if (p.n_contacts < 0 || p.n_contacts > kMaxContacts) bad("n_contacts must be in [0, 8]");
  if ((int)p.contact_points.size() != 3 * p.n_contacts) bad("contact_points must have 3*n_contacts entries");
  if (p.mode < static_cast<int>(Mode::Free) || p.mode > static_cast<int>(Mode::Prescribed))
    bad("mode must be 0 (free), 1 (bench) or 2 (prescribed)");
  if (!(p.R0 > 0) || !(p.C1 > 0) || !(p.C23 > 0) || !(p.R4 > 0) || !(p.omega_filter_tau > 0))
    bad("R0, C1, C23, R4 and omega_filter_tau must be positive");
  if (p.mode == static_cast<int>(Mode::Free) && !(p.body_mass > 0)) bad("body_mass must be positive in free flight");
}

}  // namespace

Engine::Engine(std::vector<VehicleParams> params, double dt) : n_((int)params.size()), dt_(dt), params_(std::move(params)) {
  if (n_ < 1) throw std::invalid_argument("an engine needs at least one vehicle");
  set_dt(dt);
  for (int i = 0; i < n_; ++i) check_params(params_[i], i);
  auto z = [&](std::vector<double>& v, int k) { v.assign((size_t)n_ * k, 0.0); };
#define FWMAV_X(offset, name, width, unit, doc) z(name, width);
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) z(name, width);
  FWMAV_ENGINE_BUFFERS(FWMAV_X)
  FWMAV_OUTPUT_BUFFERS(FWMAV_X)
  FWMAV_ACCUMULATOR_BUFFERS(FWMAV_X)
#undef FWMAV_X
  events.assign(n_, 0);
  active.assign(n_, 1);
  drive_.assign(n_, Drive{});
  const double origin[3] = {0, 0, 0};
  for (int i = 0; i < n_; ++i) reset_vehicle(i, origin);
}

void Engine::set_dt(double dt) {
  if (!(dt > 0) || !(dt <= 0.01)) throw std::invalid_argument("dt must be in (0, 0.01] s");
  dt_ = dt;
}

void Engine::set_params(int i, const VehicleParams& p) {
  if (i < 0 || i >= n_) throw std::out_of_range("vehicle index out of range");
  check_params(p, i);
  params_[i] = p;
}

void Engine::reset_vehicle(int i, const double p0[3]) {
  if (i < 0 || i >= n_) throw std::out_of_range("vehicle index out of range");
  double x[sx::kN] = {0};
  x[sx::kPos] = p0[0]; x[sx::kPos + 1] = p0[1]; x[sx::kPos + 2] = p0[2];
  x[sx::kQuat] = 1.0;
  const VehicleParams& p = params_[i];
  for (int m = 0; m < 2; ++m) { x[sx::kTw + m] = p.T_amb; x[sx::kTc + m] = p.T_amb; }
  if (p.mode == static_cast<int>(Mode::Prescribed)) {
    double th[3], ph[3];
    prescribed_kinematics(p, 0.0, th, ph);
    for (int m = 0; m < 2; ++m) {
      x[sx::kTheta + m] = th[0]; x[sx::kThetaDot + m] = th[1];
      x[sx::kPhi + m] = ph[0]; x[sx::kPhiDot + m] = ph[1];
    }
  }
  scatter(i, x);
  time[i] = 0.0;
  wake_t_rev[2 * i] = wake_t_rev[2 * i + 1] = -1e9;
  for (int m = 0; m < 2; ++m) {
    cl_integral[2 * i + m] = cl_voltage[2 * i + m] = cl_i_ref[2 * i + m] = cl_i_meas[2 * i + m] = 0.0;
  }
  events[i] = 0;
  active[i] = 1;
}

// The state vector x of vehicle i <-> its row in each slot's buffer (FWMAV_STATE_SLOTS).
void Engine::gather(int i, double* x) const {
#define FWMAV_X(offset, name, width, unit, doc) \
  for (int j = 0; j < width; ++j) x[sx::offset + j] = name[(size_t)width * i + j];
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
}

void Engine::scatter(int i, const double* x) {
#define FWMAV_X(offset, name, width, unit, doc) \
  for (int j = 0; j < width; ++j) name[(size_t)width * i + j] = x[sx::offset + j];
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
}

namespace {
bool state_ok(const double* x) {
  for (int j = 0; j < sx::kN; ++j)
    if (!std::isfinite(x[j])) return false;
  for (int j = 0; j < 3; ++j) {
    if (std::abs(x[sx::kVel + j]) > 1e3 || std::abs(x[sx::kOmega + j]) > 1e5 || std::abs(x[sx::kPos + j]) > 1e6) return false;
  }
  for (int m = 0; m < 2; ++m) {
    if (std::abs(x[sx::kThetaDot + m]) > 1e5 || std::abs(x[sx::kPhiDot + m]) > 1e6) return false;
    if (std::abs(x[sx::kTheta + m]) > 100.0 || std::abs(x[sx::kPhi + m]) > 100.0) return false;
    if (std::abs(x[sx::kTw + m]) > 1e4 || std::abs(x[sx::kTc + m]) > 1e4) return false;
  }
  return true;
}

// Adds w * outputs to the accumulators of vehicle i.
struct Acc {
  double lcf[3] = {0, 0, 0}, lct[3] = {0, 0, 0}, wf[6] = {0, 0, 0, 0, 0, 0};
  double pe[2] = {0, 0}, i2[2] = {0, 0}, athd[2] = {0, 0}, pa = 0;
  void add(const Outputs& o, const double* x, double w) {
    for (int j = 0; j < 3; ++j) { lcf[j] += w * o.lc_force[j]; lct[j] += w * o.lc_torque[j]; }
    for (int j = 0; j < 6; ++j) wf[j] += w * o.wing_force[j];
    for (int m = 0; m < 2; ++m) {
      pe[m] += w * o.p_elec[m];
      i2[m] += w * o.current[m] * o.current[m];
      athd[m] += w * std::abs(x[sx::kThetaDot + m]);
    }
    pa += w * o.p_aero;
  }
};
}  // namespace

void Engine::write_snapshot(int i, double t, const double* x, const double cur[2], double* row) const {
  (void)i;
  row[kSnapTime] = t;
  for (int j = 0; j < 3; ++j) row[kSnapPos + j] = x[sx::kPos + j];
  for (int j = 0; j < 4; ++j) row[kSnapQuat + j] = x[sx::kQuat + j];
  for (int j = 0; j < 3; ++j) row[kSnapOmega + j] = x[sx::kOmega + j];
  for (int m = 0; m < 2; ++m) {
    row[kSnapTheta + m] = x[sx::kTheta + m];
    row[kSnapPhi + m] = x[sx::kPhi + m];
    row[kSnapTc + m] = x[sx::kTc + m];
    row[kSnapCurrent + m] = cur[m];
  }
}

void Engine::step_vehicle(int i, int k, const int* at, int n_at, double* snap) {
  int next_at = 0;  // index of the next snapshot to write
  const auto snap_row = [&](int j) { return snap + ((long)j * n_ + i) * kSnapWidth; };
  const auto fill_frozen = [&]() {  // remaining snapshots of an inactive vehicle: its frozen state
    if (next_at >= n_at) return;
    double xf[sx::kN];
    gather(i, xf);
    for (; next_at < n_at; ++next_at) write_snapshot(i, time[i], xf, &current[2 * i], snap_row(next_at));
  };
  if (!active[i]) { fill_frozen(); return; }
  const VehicleParams& p = params_[i];
  Drive d = drive_[i];
  const bool current_loop = d.mode == DriveMode::CurrentLoop;
  if (current_loop) d.mode = DriveMode::Volts;  // derivative() sees the held voltage as raw volts
  const bool presc = p.mode == static_cast<int>(Mode::Prescribed);
  const bool free = p.mode == static_cast<int>(Mode::Free);
  double x[sx::kN], x0[sx::kN], xs[sx::kN], k1[sx::kN], k2[sx::kN], k3[sx::kN], k4[sx::kN];
  gather(i, x);
  double t = time[i];
  double* trev = &wake_t_rev[2 * i];
  const double h = dt_;
  Outputs o1, o2, o3, o4;
  Acc acc;
  for (int s = 0; s < k; ++s) {
    std::copy(x, x + sx::kN, x0);
    if (current_loop) {
      // digital PI per motor, sampled at the start of the substep, output held (zero-order hold)
      const Drive& dc = drive_[i];
      for (int m = 0; m < 2; ++m) {
        const int km = 2 * i + m;
        const double i_meas = motor_current(p, x, m, cl_voltage[km]);
        const double v_cmd = commanded_voltage(p, dc, x, m);
        cl_voltage[km] = current_loop_update(v_cmd, p.R0, i_meas, p.cl_kp, p.cl_ki, p.V_supply, h,
                                             cl_integral[km], cl_i_ref[km]);
        cl_i_meas[km] = i_meas;
        d.v_raw[m] = cl_voltage[km];
      }
    }
    derivative(p, d, t, x, trev, k1, o1);
    for (int j = 0; j < sx::kN; ++j) xs[j] = x[j] + 0.5 * h * k1[j];
    derivative(p, d, t + 0.5 * h, xs, trev, k2, o2);
    for (int j = 0; j < sx::kN; ++j) xs[j] = x[j] + 0.5 * h * k2[j];
    derivative(p, d, t + 0.5 * h, xs, trev, k3, o3);
    for (int j = 0; j < sx::kN; ++j) xs[j] = x[j] + h * k3[j];
    derivative(p, d, t + h, xs, trev, k4, o4);
    for (int j = 0; j < sx::kN; ++j) x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    if (free) {
      double nq = 0;
      for (int j = 0; j < 4; ++j) nq += x[sx::kQuat + j] * x[sx::kQuat + j];
      nq = 1.0 / std::sqrt(nq);
      for (int j = 0; j < 4; ++j) x[sx::kQuat + j] *= nq;
    }
    if (presc) {
      double th[3], ph[3];
      prescribed_kinematics(p, t + h, th, ph);
      for (int m = 0; m < 2; ++m) {
        x[sx::kTheta + m] = th[0]; x[sx::kThetaDot + m] = th[1];
        x[sx::kPhi + m] = ph[0]; x[sx::kPhiDot + m] = ph[1];
      }
    }
    if (!state_ok(x)) {
      std::copy(x0, x0 + sx::kN, x);
      events[i] |= kEvDiverged;
      active[i] = 0;
      break;
    }
    acc.add(o1, x0, h / 6.0);
    // RK4-weighted integral of the outputs over the step, each stage with its own state
    {
      double tmp[sx::kN];
      for (int j = 0; j < sx::kN; ++j) tmp[j] = x0[j] + 0.5 * h * k1[j];
      acc.add(o2, tmp, h / 3.0);
      for (int j = 0; j < sx::kN; ++j) tmp[j] = x0[j] + 0.5 * h * k2[j];
      acc.add(o3, tmp, h / 3.0);
      acc.add(o4, xs, h / 6.0);
    }
    acc_time[i] += h;
    // stroke reversal times (wake capture) and events
    for (int m = 0; m < 2; ++m) {
      if ((x0[sx::kThetaDot + m] > 0) != (x[sx::kThetaDot + m] > 0)) trev[m] = t + h;
      if (x[sx::kTc + m] > p.case_limit_c) events[i] |= kEvCaseLimit;
      if (x[sx::kTw + m] > p.winding_limit_c) events[i] |= kEvWindingLimit;
    }
    if (o1.stopper) events[i] |= kEvStopperHit;
    if (free) {
      if (o1.contact) {
        if (!(events[i] & kEvGroundContact) && o1.contact_speed > p.crash_speed) events[i] |= kEvCrashed;
        events[i] |= kEvGroundContact;
        double sp = 0, sw = 0;
        for (int j = 0; j < 3; ++j) { sp += x[sx::kVel + j] * x[sx::kVel + j]; sw += x[sx::kOmega + j] * x[sx::kOmega + j]; }
        if (sp < 0.05 * 0.05 && sw < 0.5 * 0.5) events[i] |= kEvLanded; else events[i] &= ~kEvLanded;
      } else {
        events[i] &= ~(kEvGroundContact | kEvLanded);
      }
    }
    t += h;
    if (next_at < n_at && s + 1 == at[next_at]) {  // snapshot after this substep
      Outputs os;
      double dxs[sx::kN];
      derivative(p, d, t, x, trev, dxs, os);
      for (; next_at < n_at && at[next_at] == s + 1; ++next_at) write_snapshot(i, t, x, os.current, snap_row(next_at));
    }
  }
  scatter(i, x);
  time[i] = t;
  if (next_at < n_at) {  // diverged during the call: the restored state for the remaining snapshots
    Outputs os;
    double dxs[sx::kN];
    derivative(p, d, t, x, trev, dxs, os);
    for (; next_at < n_at; ++next_at) write_snapshot(i, t, x, os.current, snap_row(next_at));
  }
  for (int j = 0; j < 3; ++j) { acc_lc_force[3 * i + j] += acc.lcf[j]; acc_lc_torque[3 * i + j] += acc.lct[j]; }
  for (int j = 0; j < 6; ++j) acc_wing_force[6 * i + j] += acc.wf[j];
  for (int m = 0; m < 2; ++m) {
    acc_p_elec[2 * i + m] += acc.pe[m];
    acc_current_sq[2 * i + m] += acc.i2[m];
    acc_abs_theta_dot[2 * i + m] += acc.athd[m];
  }
  acc_p_aero[i] += acc.pa;
}

void Engine::outputs_vehicle(int i) {
  double x[sx::kN], dx[sx::kN];
  gather(i, x);
  Outputs o;
  Drive d = drive_[i];
  if (d.mode == DriveMode::CurrentLoop) {  // the voltage the current loop holds now
    d.mode = DriveMode::Volts;
    d.v_raw[0] = cl_voltage[2 * i];
    d.v_raw[1] = cl_voltage[2 * i + 1];
  }
  derivative(params_[i], d, time[i], x, &wake_t_rev[2 * i], dx, o);
  for (int m = 0; m < 2; ++m) {
    voltage[2 * i + m] = o.voltage[m];
    current[2 * i + m] = o.current[m];
    p_elec[2 * i + m] = o.p_elec[m];
    motor_torque[2 * i + m] = o.motor_torque[m];
  }
  p_aero[i] = o.p_aero;
  for (int j = 0; j < 3; ++j) { lc_force[3 * i + j] = o.lc_force[j]; lc_torque[3 * i + j] = o.lc_torque[j]; }
  for (int j = 0; j < 6; ++j) wing_force[6 * i + j] = o.wing_force[j];
}

static int resolve_threads(int n_threads) {
#ifdef _OPENMP
  return n_threads > 0 ? n_threads : omp_get_num_procs();
#else
  (void)n_threads;
  return 1;
#endif
}

void Engine::step(int k, int n_threads) {
  if (k < 0) throw std::invalid_argument("number of substeps must be >= 0");
  const int nt = resolve_threads(n_threads);
  // small calls (few vehicles or few substeps) stay on one thread: waking the team costs more
  const bool parallel = nt > 1 && (long)n_ * (long)k >= 2000;
#pragma omp parallel for schedule(static) num_threads(nt) if (parallel)
  for (int i = 0; i < n_; ++i) step_vehicle(i, k);
  (void)nt;
  compute_outputs(n_threads);
}

void Engine::step_sampled(int k, const std::vector<int>& at, int n_threads, double* snap) {
  if (k < 0) throw std::invalid_argument("number of substeps must be >= 0");
  for (std::size_t j = 0; j < at.size(); ++j) {
    if (at[j] < 1 || at[j] > k) throw std::invalid_argument("snapshot substeps must lie in 1..k");
    if (j > 0 && at[j] < at[j - 1]) throw std::invalid_argument("snapshot substeps must be ascending");
  }
  if (!at.empty() && snap == nullptr) throw std::invalid_argument("no snapshot buffer");
  const int nt = resolve_threads(n_threads);
  const bool parallel = nt > 1 && (long)n_ * (long)k >= 2000;
  const int n_at = static_cast<int>(at.size());
#pragma omp parallel for schedule(static) num_threads(nt) if (parallel)
  for (int i = 0; i < n_; ++i) step_vehicle(i, k, at.data(), n_at, snap);
  (void)nt;
  compute_outputs(n_threads);
}

void Engine::compute_outputs(int n_threads) {
  const int nt = resolve_threads(n_threads);
#pragma omp parallel for schedule(static) num_threads(nt) if (n_ >= 64)
  for (int i = 0; i < n_; ++i) outputs_vehicle(i);
  (void)nt;
}

void Engine::reset_accumulators() {
#define FWMAV_X(name, width, unit, doc) std::fill(name.begin(), name.end(), 0.0);
  FWMAV_ACCUMULATOR_BUFFERS(FWMAV_X)
#undef FWMAV_X
}

double Engine::energy(int i) const {
  if (i < 0 || i >= n_) throw std::out_of_range("vehicle index out of range");
  double x[sx::kN];
  gather(i, x);
  return mechanical_energy(params_[i], x);
}

}  // namespace fwmav
