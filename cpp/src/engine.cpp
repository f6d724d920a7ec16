#include "fwmav/engine.hpp"

#include "fwmav/lanes.hpp"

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

Engine::Engine(std::vector<VehicleParams> params, double dt)
    : n_((int)params.size()), dt_(dt), lanes_(kLanes), params_(std::move(params)) {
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

int Engine::max_lanes() { return kLanes; }

void Engine::set_lanes(int lanes) {
  if (lanes != 1 && lanes != kLanes)
    throw std::invalid_argument("lanes must be 1 or " + std::to_string(kLanes) + " (Engine.max_lanes)");
  lanes_ = lanes;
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
  // the outputs of the last substep too: a reset vehicle reads as a new one until its first step
#define FWMAV_X(name, width, unit, doc) \
  for (int k = 0; k < (width); ++k) name[(size_t)(width) * i + k] = 0.0;
  FWMAV_OUTPUT_BUFFERS(FWMAV_X)
#undef FWMAV_X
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
// The state's validity bounds, per lane: every component finite (x - x is 0 only for finite x), and
// the speeds, angles and temperatures within physical bounds. A lane outside them has diverged.
template <class T>
typename T::Mask state_ok(const T* x) {
  using M = typename T::Mask;
  M ok(true);
  for (int j = 0; j < sx::kN; ++j) ok = ok && (x[j] - x[j] == T(0.0));
  for (int j = 0; j < 3; ++j)
    ok = ok && abs(x[sx::kVel + j]) <= T(1e3) && abs(x[sx::kOmega + j]) <= T(1e5) && abs(x[sx::kPos + j]) <= T(1e6);
  for (int m = 0; m < 2; ++m) {
    ok = ok && abs(x[sx::kThetaDot + m]) <= T(1e5) && abs(x[sx::kPhiDot + m]) <= T(1e6);
    ok = ok && abs(x[sx::kTheta + m]) <= T(100.0) && abs(x[sx::kPhi + m]) <= T(100.0);
    ok = ok && abs(x[sx::kTw + m]) <= T(1e4) && abs(x[sx::kTc + m]) <= T(1e4);
  }
  return ok;
}

// Fraction theta in [0, 1] of an RK4 segment at which a pitch stopper's contact switches
// (step_group). The state along the segment is RK4's continuous extension (dense output)
// x(theta) = x0 + hh (b1 k1 + b2 k2 + b3 k3 + b4 k4), b1 = theta - 3/2 theta^2 + 2/3 theta^3,
// b2 = b3 = theta^2 - 2/3 theta^3, b4 = -theta^2/2 + 2/3 theta^3 (Hairer, Norsett & Wanner I,
// II.6), the same extension the lane is put back on, so that the switching wing sits on its
// switching surface there. Root by Newton from the linear guess of the end values: of the
// penetration s phi - phi_stop (s = sign(phi) at the end) at a touch-down from outside the stopper
// or while the push stays positive; of the push k (s phi - phi_stop) + c s phidot otherwise.
// ph[5], phd[5]: phi and phidot at the segment's start and the four stage slopes k1..k4 of each.
double stopper_switch_fraction(bool held, const double ph[5], const double phd[5], double ph_end, double phd_end,
                               double ex0, double push1, double phi_stop, double k_stop, double c_stop,
                               double hh) {
  const double sg = ph_end > 0.0 ? 1.0 : -1.0;
  const bool on_ex = (!held && ex0 <= 0.0) || (held && push1 > 0.0);
  const double wx = on_ex ? 1.0 : k_stop, wv = on_ex ? 0.0 : c_stop;  // g = wx (s phi - phi_stop) + wv s phidot
  const auto g_of = [&](double th, double& dg) {
    const double t2 = th * th, t3 = t2 * th;
    const double b1 = th - 1.5 * t2 + (2.0 / 3.0) * t3, b23 = t2 - (2.0 / 3.0) * t3, b4 = -0.5 * t2 + (2.0 / 3.0) * t3;
    const double d1 = 1.0 - 3.0 * th + 2.0 * t2, d23 = 2.0 * th - 2.0 * t2, d4 = -th + 2.0 * t2;
    const double p = ph[0] + hh * (b1 * ph[1] + b23 * (ph[2] + ph[3]) + b4 * ph[4]);
    const double v = phd[0] + hh * (b1 * phd[1] + b23 * (phd[2] + phd[3]) + b4 * phd[4]);
    const double dp = hh * (d1 * ph[1] + d23 * (ph[2] + ph[3]) + d4 * ph[4]);
    const double dv = hh * (d1 * phd[1] + d23 * (phd[2] + phd[3]) + d4 * phd[4]);
    dg = wx * sg * dp + wv * sg * dv;
    return wx * (sg * p - phi_stop) + wv * sg * v;
  };
  const double g0 = wx * (sg * ph[0] - phi_stop) + wv * sg * phd[0];
  const double g1 = wx * (sg * ph_end - phi_stop) + wv * sg * phd_end;
  double th = (g0 == g1) ? 1.0 : std::min(1.0, std::max(0.0, g0 / (g0 - g1)));
  for (int it = 0; it < 8; ++it) {
    double dg;
    const double g = g_of(th, dg);
    if (!(std::abs(dg) > 0.0)) break;
    const double tn = std::min(1.0, std::max(0.0, th - g / dg));
    if (tn == th) break;
    th = tn;
  }
  return th;
}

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

template <int W>
void Engine::step_group(int first, int k, const int* at, int n_at, double* snap) {
  using T = Pack<W>;
  using M = typename T::Mask;
  const int nl = std::min(W, n_ - first);  // real lanes; the others repeat vehicle `first`, unused
  int idx[W];
  bool live[W], dead0[W];  // integrating; inactive from the start of the call
  for (int l = 0; l < W; ++l) {
    idx[l] = first + (l < nl ? l : 0);
    live[l] = l < nl && active[idx[l]];
    dead0[l] = l < nl && !active[idx[l]];
  }
  const auto snap_row = [&](int j, int i) { return snap + ((long)j * n_ + i) * kSnapWidth; };
  int next_at = 0;  // index of the next snapshot to write
  bool any_live = false;
  for (int l = 0; l < nl; ++l) any_live = any_live || live[l];
  if (!any_live) {  // every vehicle of the group inactive: its frozen state in the snapshots
    for (int l = 0; l < nl && n_at > 0; ++l) {
      double xf[sx::kN];
      gather(idx[l], xf);
      for (int j = 0; j < n_at; ++j) write_snapshot(idx[l], time[idx[l]], xf, &current[2 * idx[l]], snap_row(j, idx[l]));
    }
    return;
  }
  // hot copies of the group's parameters and drives (lanes.hpp)
  LaneParams<T> p;
  LaneDrive<T> d;
  bool cl_lane[W];
  bool any_cl = false;
  for (int l = 0; l < W; ++l) {
    p.set_lane(l, params_[idx[l]]);
    Drive dl = drive_[idx[l]];
    cl_lane[l] = l < nl && dl.mode == DriveMode::CurrentLoop;
    any_cl = any_cl || (cl_lane[l] && live[l]);
    if (dl.mode == DriveMode::CurrentLoop) dl.mode = DriveMode::Volts;  // derivative sees the held voltage
    d.set_lane(l, dl);
  }
  prepare_lanes(p);
  const M free = p.mode == T((double)static_cast<int>(Mode::Free));
  const M presc = p.mode == T((double)static_cast<int>(Mode::Prescribed));
  const bool any_free = any(free), any_presc = any(presc);
  // state, time, stroke reversals, current-loop state of the group (lane l = vehicle idx[l])
  T x[sx::kN], x0[sx::kN], xs[sx::kN], k1[sx::kN], k2[sx::kN], k3[sx::kN], k4[sx::kN];
  T t, trev[2], cli[2], clv[2], clr[2], clm[2];
  for (int l = 0; l < W; ++l) {
    const int i = idx[l];
    double xl[sx::kN];
    gather(i, xl);
    for (int j = 0; j < sx::kN; ++j) x[j].set(l, xl[j]);
    t.set(l, time[i]);
    for (int m = 0; m < 2; ++m) {
      trev[m].set(l, wake_t_rev[2 * i + m]);
      cli[m].set(l, cl_integral[2 * i + m]); clv[m].set(l, cl_voltage[2 * i + m]);
      clr[m].set(l, cl_i_ref[2 * i + m]); clm[m].set(l, cl_i_meas[2 * i + m]);
    }
  }
  const auto mask_of = [](const bool* b) {
    M r(false);
    for (int l = 0; l < W; ++l) r.set(l, b[l]);
    return r;
  };
  M live_m = mask_of(live);
  const M cl_m = mask_of(cl_lane);
  const double h = dt_;
  LaneOutputs<T> o1, o1_later, o2, o3, o4;
  LaneOutputs<T>* po1 = &o1;  // where rk4 writes its first stage's outputs (o1: the substep's first)
  // RK4-weighted integrals of the outputs, this call
  T a_lcf[3], a_lct[3], a_wf[6], a_pe[2], a_i2[2], a_athd[2], a_pa(0.0), a_t(0.0);
  for (int j = 0; j < 3; ++j) a_lcf[j] = a_lct[j] = T(0.0);
  for (int j = 0; j < 6; ++j) a_wf[j] = T(0.0);
  for (int m = 0; m < 2; ++m) a_pe[m] = a_i2[m] = a_athd[m] = T(0.0);
  // the same integrals over one substep (added to the call's in the lanes that stay live)
  T s_lcf[3], s_lct[3], s_wf[6], s_pe[2], s_i2[2], s_athd[2], s_pa;
  const auto acc_add = [&](const LaneOutputs<T>& o, const T* xx, T w, M on) {
    for (int j = 0; j < 3; ++j) {
      s_lcf[j] = select(on, s_lcf[j] + w * o.lc_force[j], s_lcf[j]);
      s_lct[j] = select(on, s_lct[j] + w * o.lc_torque[j], s_lct[j]);
    }
    for (int j = 0; j < 6; ++j) s_wf[j] = select(on, s_wf[j] + w * o.wing_force[j], s_wf[j]);
    for (int m = 0; m < 2; ++m) {
      s_pe[m] = select(on, s_pe[m] + w * o.p_elec[m], s_pe[m]);
      s_i2[m] = select(on, s_i2[m] + w * o.current[m] * o.current[m], s_i2[m]);
      s_athd[m] = select(on, s_athd[m] + w * abs(xx[sx::kThetaDot + m]), s_athd[m]);
    }
    s_pa = select(on, s_pa + w * o.p_aero, s_pa);
  };
  // snapshots after this substep: live lanes and lanes that diverged during the call at their
  // (restored) state, lanes inactive from the start at their frozen state and stored current
  const auto write_snaps = [&](int upto_s) {
    LaneOutputs<T> os;
    T dxs[sx::kN];
    derivative_lanes(p, d, t, x, trev, dxs, os);
    for (; next_at < n_at && at[next_at] <= upto_s; ++next_at)
      for (int l = 0; l < nl; ++l) {
        double xl[sx::kN], cur[2];
        for (int j = 0; j < sx::kN; ++j) xl[j] = x[j][l];
        for (int m = 0; m < 2; ++m) cur[m] = dead0[l] ? current[2 * idx[l] + m] : os.current[m][l];
        write_snapshot(idx[l], t[l], xl, cur, snap_row(next_at, idx[l]));
      }
  };
  // Pitch-stopper events (free and bench lanes). The stoppers' contact state is held over each
  // RK4 segment, so the right-hand side is smooth within it; where the contact rule at the
  // segment's end disagrees with the held state, the switch is located inside the segment on
  // RK4's continuous extension (cubic Hermite root of the penetration at a touch-down, the
  // push's linear root at a lift-off), the lane is put back to the located instant on that
  // extension (third-order dense output, Hairer-Norsett-Wanner II.6) and integrated on from there
  // with the switched state. Up to kMaxSegments segments per substep (both wings, rebounds).
  constexpr int kMaxSegments = 4;
  const M event_lanes = !presc;
  const bool any_events = any(event_lanes && p.stoppers_on != T(0.0));
  T s2[sx::kN], s3[sx::kN];  // stage states 2 and 3 (stage 4 is xs)
  const auto rk4 = [&](const T* xa, T ta, T hh, const StopperRegime<T>* rg, T* xo, bool have_k1) {
    const T hm = ta + 0.5 * hh, he = ta + hh;
    if (!have_k1) derivative_lanes(p, d, ta, xa, trev, k1, *po1, rg);
    for (int j = 0; j < sx::kN; ++j) s2[j] = xa[j] + 0.5 * hh * k1[j];
    derivative_lanes(p, d, hm, s2, trev, k2, o2, rg);
    for (int j = 0; j < sx::kN; ++j) s3[j] = xa[j] + 0.5 * hh * k2[j];
    derivative_lanes(p, d, hm, s3, trev, k3, o3, rg);
    for (int j = 0; j < sx::kN; ++j) xs[j] = xa[j] + hh * k3[j];
    derivative_lanes(p, d, he, xs, trev, k4, o4, rg);
    for (int j = 0; j < sx::kN; ++j) xo[j] = xa[j] + hh / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
  };
  T xseg[sx::kN], xend[sx::kN];
  // lanes whose ground-contact (or landed) event bit is set: the event loop clears it when the
  // contact ends
  bool contact0[W];
  for (int l = 0; l < W; ++l) contact0[l] = l < nl && (events[idx[l]] & (kEvGroundContact | kEvLanded));
  M in_contact = mask_of(contact0);
  for (int s = 0; s < k; ++s) {
    std::copy(x, x + sx::kN, x0);
    if (any_cl) {
      // digital PI per motor, sampled at the start of the substep, output held (zero-order hold)
      const M on = cl_m && live_m;
      for (int m = 0; m < 2; ++m) {
        const T i_meas = motor_current_lanes(p, x, m, clv[m]);
        const T v_cmd = commanded_voltage_lanes(p, d, x, m);
        T integ = cli[m], iref = clr[m];
        const T v = current_loop_update_lanes(v_cmd, p.R0, i_meas, p.cl_kp, p.cl_ki, p.V_supply, T(h), integ, iref);
        cli[m] = select(on, integ, cli[m]);
        clr[m] = select(on, iref, clr[m]);
        clv[m] = select(on, v, clv[m]);
        clm[m] = select(on, i_meas, clm[m]);
        d.v_raw[m] = select(on, clv[m], d.v_raw[m]);
      }
    }
    const T t1(t + h);
    for (int j = 0; j < 3; ++j) s_lcf[j] = s_lct[j] = T(0.0);
    for (int j = 0; j < 6; ++j) s_wf[j] = T(0.0);
    for (int m = 0; m < 2; ++m) s_pe[m] = s_i2[m] = s_athd[m] = T(0.0);
    s_pa = T(0.0);
    if (!any_events) {
      rk4(x, t, T(h), nullptr, x, false);  // (o1 stays the substep's first evaluation)
      const M all_m(true);
      const T hh(h);  // the weights as the event path writes them (same bits)
      acc_add(o1, x0, hh * T(1.0 / 6.0), all_m);
      acc_add(o2, s2, hh * T(1.0 / 3.0), all_m);
      acc_add(o3, s3, hh * T(1.0 / 3.0), all_m);
      acc_add(o4, xs, hh * T(1.0 / 6.0), all_m);
    } else {
      StopperRegime<T> rg;
      rg.hold = event_lanes;
      T ex[2], push[2];
      stopper_contact_lanes(p, x0, rg.contact, ex, push);
      M pending(true);  // lanes whose substep is not finished
      T ta = t, hh(h);
      std::copy(x0, x0 + sx::kN, xseg);
      for (int seg = 0; seg < kMaxSegments && any(pending); ++seg) {
        rk4(xseg, ta, hh, &rg, xend, false);
        po1 = &o1_later;  // later segments: o1 keeps the substep's first evaluation
        // the contact rule at the segment's end against the held state
        M c1[2];
        T ex1[2], push1[2];
        stopper_contact_lanes(p, xend, c1, ex1, push1);
        M ev(false), evw[2];
        for (int m = 0; m < 2; ++m) {
          evw[m] = pending && event_lanes && ((c1[m] && !rg.contact[m]) || (!c1[m] && rg.contact[m]));
          ev = ev || evw[m];
        }
        if (seg == kMaxSegments - 1) ev = M(false);
        // fraction theta of the segment at which the first switch happens, per lane
        T theta(1.0);
        M trig[2] = {M(false), M(false)};
        if (any(ev)) {
          T ex0[2], push0[2];
          M c0[2];
          stopper_contact_lanes(p, xseg, c0, ex0, push0);
          const T c_stop = stopper_damping_lanes(p);
          T th_w[2];
          for (int m = 0; m < 2; ++m) {
            th_w[m] = T(2.0);
            const int jp = sx::kPhi + m, jv = sx::kPhiDot + m;
            for (int l = 0; l < W; ++l) {
              if (!evw[m][l]) continue;
              const double ph[5] = {xseg[jp][l], k1[jp][l], k2[jp][l], k3[jp][l], k4[jp][l]};
              const double phd[5] = {xseg[jv][l], k1[jv][l], k2[jv][l], k3[jv][l], k4[jv][l]};
              th_w[m].set(l, stopper_switch_fraction(rg.contact[m][l], ph, phd, xend[jp][l], xend[jv][l], ex0[m][l],
                                                     push1[m][l], p.phi_stop[l], p.k_stop[l], c_stop[l], hh[l]));
            }
          }
          theta = min(th_w[0], th_w[1]);
          // switches within 1e-9 of the segment of each other are one (both wings of a symmetric
          // vehicle touch together: which is first is decided by rounding)
          for (int m = 0; m < 2; ++m) trig[m] = evw[m] && th_w[m] <= theta + 1e-9;
        }
        const M done = pending && !ev;
        // the segment's outputs: whole (finished lanes) or up to theta on the extension (RK4 dense
        // output weights b_i(theta), b_i(1) = 1/6, 1/3, 1/3, 1/6)
        const T th2 = theta * theta, th3 = th2 * theta;
        const T b1 = select(ev, theta - 1.5 * th2 + (2.0 / 3.0) * th3, T(1.0 / 6.0));
        const T b23 = select(ev, th2 - (2.0 / 3.0) * th3, T(1.0 / 3.0));
        const T b4 = select(ev, -0.5 * th2 + (2.0 / 3.0) * th3, T(1.0 / 6.0));
        acc_add(seg == 0 ? o1 : o1_later, xseg, hh * b1, pending);
        acc_add(o2, s2, hh * b23, pending);
        acc_add(o3, s3, hh * b23, pending);
        acc_add(o4, xs, hh * b4, pending);
        for (int j = 0; j < sx::kN; ++j) x[j] = select(done, xend[j], x[j]);
        if (!any(ev)) break;
        // the lanes with a switch: on to the located instant, the switched wing's contact toggled
        for (int j = 0; j < sx::kN; ++j) {
          const T xt = xseg[j] + hh * (b1 * k1[j] + b23 * (k2[j] + k3[j]) + b4 * k4[j]);
          xseg[j] = select(ev, xt, xseg[j]);
        }
        ta = select(ev, ta + theta * hh, ta);
        hh = select(ev, t1 - ta, hh);
        for (int m = 0; m < 2; ++m) rg.contact[m] = select(trig[m], !rg.contact[m], rg.contact[m]);
        pending = ev;
      }
    }
    po1 = &o1;
    if (any_free) {
      T nq(0.0);
      for (int j = 0; j < 4; ++j) nq += x[sx::kQuat + j] * x[sx::kQuat + j];
      nq = 1.0 / sqrt(nq);
      for (int j = 0; j < 4; ++j) x[sx::kQuat + j] = select(free, x[sx::kQuat + j] * nq, x[sx::kQuat + j]);
    }
    if (any_presc) {
      T pth[3], pph[3];
      prescribed_kinematics_lanes(p, t1, pth, pph);
      for (int m = 0; m < 2; ++m) {
        x[sx::kTheta + m] = select(presc, pth[0], x[sx::kTheta + m]);
        x[sx::kThetaDot + m] = select(presc, pth[1], x[sx::kThetaDot + m]);
        x[sx::kPhi + m] = select(presc, pph[0], x[sx::kPhi + m]);
        x[sx::kPhiDot + m] = select(presc, pph[1], x[sx::kPhiDot + m]);
      }
    }
    // divergence, per lane: the vehicle is put back to the start of the substep and frozen; its
    // lane keeps being computed (on the frozen state) and discarded, its neighbours are unaffected
    const M diverged = live_m && !state_ok(x);
    if (any(diverged)) {
      for (int l = 0; l < nl; ++l) {
        if (!diverged[l]) continue;
        live[l] = false;
        events[idx[l]] |= kEvDiverged;
        active[idx[l]] = 0;
      }
      live_m = mask_of(live);
    }
    any_live = any(live_m);
    for (int j = 0; j < sx::kN; ++j) x[j] = select(live_m, x[j], x0[j]);
    for (int j = 0; j < 3; ++j) {
      a_lcf[j] = select(live_m, a_lcf[j] + s_lcf[j], a_lcf[j]);
      a_lct[j] = select(live_m, a_lct[j] + s_lct[j], a_lct[j]);
    }
    for (int j = 0; j < 6; ++j) a_wf[j] = select(live_m, a_wf[j] + s_wf[j], a_wf[j]);
    for (int m = 0; m < 2; ++m) {
      a_pe[m] = select(live_m, a_pe[m] + s_pe[m], a_pe[m]);
      a_i2[m] = select(live_m, a_i2[m] + s_i2[m], a_i2[m]);
      a_athd[m] = select(live_m, a_athd[m] + s_athd[m], a_athd[m]);
    }
    a_pa = select(live_m, a_pa + s_pa, a_pa);
    a_t = select(live_m, a_t + h, a_t);
    // stroke reversal times (wake capture), and events per vehicle (the lane loop only where a
    // lane has one: limits, stopper hits, ground contact or a contact that just ended)
    M case_hot(false), winding_hot(false);
    for (int m = 0; m < 2; ++m) {
      const M rev = live_m && ((x0[sx::kThetaDot + m] > T(0.0)) != (x[sx::kThetaDot + m] > T(0.0)));
      trev[m] = select(rev, t1, trev[m]);
      case_hot = case_hot || x[sx::kTc + m] > p.case_limit_c;
      winding_hot = winding_hot || x[sx::kTw + m] > p.winding_limit_c;
    }
    const M ev_any = live_m && (case_hot || winding_hot || o1.stopper || (free && (o1.contact || in_contact)));
    for (int l = 0; l < nl && any(ev_any); ++l) {
      if (!ev_any[l]) continue;
      const int i = idx[l];
      const VehicleParams& pv = params_[i];
      if (case_hot[l]) events[i] |= kEvCaseLimit;
      if (winding_hot[l]) events[i] |= kEvWindingLimit;
      if (o1.stopper[l]) events[i] |= kEvStopperHit;
      if (pv.mode == static_cast<int>(Mode::Free)) {
        if (o1.contact[l]) {
          if (!(events[i] & kEvGroundContact) && o1.contact_speed[l] > pv.crash_speed) events[i] |= kEvCrashed;
          events[i] |= kEvGroundContact;
          double sp = 0, sw = 0;
          for (int j = 0; j < 3; ++j) {
            sp += x[sx::kVel + j][l] * x[sx::kVel + j][l];
            sw += x[sx::kOmega + j][l] * x[sx::kOmega + j][l];
          }
          if (sp < 0.05 * 0.05 && sw < 0.5 * 0.5) events[i] |= kEvLanded; else events[i] &= ~kEvLanded;
        } else {
          events[i] &= ~(kEvGroundContact | kEvLanded);
        }
      }
    }
    in_contact = select(live_m, free && o1.contact, in_contact);
    t = select(live_m, t1, t);
    if (next_at < n_at && s + 1 == at[next_at]) write_snaps(s + 1);
    if (!any_live) break;  // the whole group diverged: the remaining snapshots below
  }
  if (next_at < n_at) write_snaps(k);
  for (int l = 0; l < nl; ++l) {
    const int i = idx[l];
    double xl[sx::kN];
    for (int j = 0; j < sx::kN; ++j) xl[j] = x[j][l];
    scatter(i, xl);
    time[i] = t[l];
    for (int m = 0; m < 2; ++m) {
      wake_t_rev[2 * i + m] = trev[m][l];
      cl_integral[2 * i + m] = cli[m][l]; cl_voltage[2 * i + m] = clv[m][l];
      cl_i_ref[2 * i + m] = clr[m][l]; cl_i_meas[2 * i + m] = clm[m][l];
    }
    acc_time[i] += a_t[l];
    for (int j = 0; j < 3; ++j) { acc_lc_force[3 * i + j] += a_lcf[j][l]; acc_lc_torque[3 * i + j] += a_lct[j][l]; }
    for (int j = 0; j < 6; ++j) acc_wing_force[6 * i + j] += a_wf[j][l];
    for (int m = 0; m < 2; ++m) {
      acc_p_elec[2 * i + m] += a_pe[m][l];
      acc_current_sq[2 * i + m] += a_i2[m][l];
      acc_abs_theta_dot[2 * i + m] += a_athd[m][l];
    }
    acc_p_aero[i] += a_pa[l];
  }
}

template void Engine::step_group<1>(int, int, const int*, int, double*);
template void Engine::step_group<kLanes>(int, int, const int*, int, double*);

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
  step_all(k, nullptr, 0, nullptr, n_threads);
  compute_outputs(n_threads);
}

// Lane groups of lanes_ vehicles, split across the threads.
void Engine::step_all(int k, const int* at, int n_at, double* snap, int n_threads) {
  const int nt = resolve_threads(n_threads);
  // small calls (few vehicles or few substeps) stay on one thread: waking the team costs more
  const bool parallel = nt > 1 && (long)n_ * (long)k >= 2000;
  const int W = lanes_;
  const int ng = (n_ + W - 1) / W;
#pragma omp parallel for schedule(static) num_threads(nt) if (parallel)
  for (int g = 0; g < ng; ++g) {
    const int first = g * W, nl = std::min(W, n_ - first);
    // a group costs about kLanes / 3.7 one-lane evaluations (docs/performance.md): a tail of one or
    // two vehicles is cheaper one lane at a time (same trajectories either way)
    if (W == 1 || nl <= 2) {
      for (int i = first; i < first + nl; ++i) step_group<1>(i, k, at, n_at, snap);
    } else {
      step_group<kLanes>(first, k, at, n_at, snap);
    }
  }
  (void)nt;
}

void Engine::step_sampled(int k, const std::vector<int>& at, int n_threads, double* snap) {
  if (k < 0) throw std::invalid_argument("number of substeps must be >= 0");
  for (std::size_t j = 0; j < at.size(); ++j) {
    if (at[j] < 1 || at[j] > k) throw std::invalid_argument("snapshot substeps must lie in 1..k");
    if (j > 0 && at[j] < at[j - 1]) throw std::invalid_argument("snapshot substeps must be ascending");
  }
  if (!at.empty() && snap == nullptr) throw std::invalid_argument("no snapshot buffer");
  step_all(k, at.data(), static_cast<int>(at.size()), snap, n_threads);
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
