// Lane-group data of the hot loop: the parameters, drive commands and outputs of W vehicles, one
// Pack<W> per scalar (structure of arrays over the lanes).
//
// Hot / cold split (as Box2D v3 keeps a solver-only SoA copy of its bodies): VehicleParams (one
// struct per vehicle, params.hpp) stays the master copy — what set_params, the Python accessors
// and the event thresholds read. The integrator gathers a LaneParams<Pack<W>> for each lane group
// once per step() call (a few thousand doubles, amortised over the call's substeps) and the
// derivative reads only that: each parameter of the W vehicles is one aligned vector load, with
// no per-vehicle pointer chasing (std::vector members) inside the 4 x substeps derivative calls.
// Integer parameters (mode, switches, counts) are held as doubles so that comparing them yields a
// lane mask directly; the variable-length arrays (strips, damper plates, contact points) are
// padded to kMaxLaneArray and their loops run to the group's largest count, masked per lane.
#pragma once
#include <algorithm>
#include <array>
#include <vector>

#include "fwmav/dynamics.hpp"
#include "fwmav/fields.hpp"
#include "fwmav/pack.hpp"
#include "fwmav/params.hpp"

namespace fwmav {

constexpr int kMaxLaneArray = 32;  // >= kMaxStrips, 3 * kMaxDamperPlates, 3 * kMaxContacts
static_assert(kMaxLaneArray >= kMaxStrips && kMaxLaneArray >= 3 * kMaxDamperPlates && kMaxLaneArray >= 3 * kMaxContacts);

template <class T, class F> struct LaneField;
template <class T> struct LaneField<T, int> { using type = T; };
template <class T> struct LaneField<T, double> { using type = T; };
template <class T> struct LaneField<T, ft::int2> { using type = std::array<T, 2>; };
template <class T> struct LaneField<T, ft::real2> { using type = std::array<T, 2>; };
template <class T> struct LaneField<T, ft::real3> { using type = std::array<T, 3>; };
template <class T> struct LaneField<T, ft::real6> { using type = std::array<T, 6>; };
template <class T> struct LaneField<T, ft::reals> { using type = std::array<T, kMaxLaneArray>; };

namespace lane_detail {
template <class T> inline void put(T& d, int l, double v) { d.set(l, v); }
template <class T> inline void put(T& d, int l, int v) { d.set(l, (double)v); }
template <class T, std::size_t N, class S>
inline void put(std::array<T, N>& d, int l, const std::array<S, N>& v) {
  for (std::size_t j = 0; j < N; ++j) d[j].set(l, (double)v[j]);
}
template <class T>
inline void put(std::array<T, kMaxLaneArray>& d, int l, const std::vector<double>& v) {
  for (int j = 0; j < kMaxLaneArray; ++j) d[j].set(l, j < (int)v.size() ? v[j] : 0.0);
}
}  // namespace lane_detail

// The 10-DOF mass matrix of a lane group by blocks (generalized speeds: body v, omega (0..5), then
// flap and pitch rate of wing 0 (6, 7) and wing 1 (8, 9)). No inertia couples the two wings' speeds
// directly (each wing part moves with the body and its own two angles), so M is an arrow:
//   M = [ A    C0^T  C1^T ]     A: 6 x 6 body block, symmetric: its lower triangle, packed
//       [ C0   D0    0    ]     C_i: 2 x 6, wing i's rows against the body columns
//       [ C1   0     D1   ]     D_i: 2 x 2, symmetric: (0,0), (1,0), (1,1)
// which the solve (dynamics.cpp, solve_accelerations) eliminates wing by wing instead of factoring
// a dense 10 x 10 matrix, and only the 51 entries that can be nonzero are stored and summed.
template <class T>
struct MassMatrix {
  static constexpr int li(int r, int c) { return r * (r + 1) / 2 + c; }  // packed lower, r >= c
  T A[21];
  T C[2][2][6];
  T D[2][3];
  T& a(int r, int c) { return A[li(r, c)]; }
  const T& a(int r, int c) const { return A[li(r, c)]; }
  void set_zero() {
    for (T& v : A) v = T(0.0);
    for (int i = 0; i < 2; ++i) {
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 6; ++c) C[i][r][c] = T(0.0);
      for (int j = 0; j < 3; ++j) D[i][j] = T(0.0);
    }
  }
};

template <class T>
struct LaneParams {
#define FWMAV_X(ftype, name, unit, doc, ...) typename LaneField<T, ftype>::type name;
  FWMAV_PARAM_FIELDS(FWMAV_X)
#undef FWMAV_X
  struct {
    std::array<T, kNumEffects> on, p0, p1;
  } effects;
  // loop bounds of the group: the largest count over its lanes
  int max_strips = 0, max_dampers = 0, max_contacts = 0;
  // derived from the parameters once per group (prepare_lanes): the strips' added-mass moments
  // per wing
  T strip_moments[2][3][3];
  // per strip: 0.5 rho c dr, C_rot rho c^2 dr, the centre of pressure's and the mid-chord's offset
  // from the pitch axis (z_cp = (cop_hat - x0_hat) c, z_m = (0.5 - x0_hat) c)
  T strip_q[kMaxLaneArray], strip_rot[kMaxLaneArray], strip_zc[kMaxLaneArray], strip_zm[kMaxLaneArray];
  T stop_c;  // the pitch stoppers' damping [N m s/rad]
  // the part of the mass matrix that does not depend on the state: the core body, the hubs
  // (their flap-only inertia about the fixed shaft axis) and the reflected rotor inertias
  MassMatrix<T> rigid_const;

  // Lane l <- vehicle p.
  void set_lane(int l, const VehicleParams& p) {
    using lane_detail::put;
#define FWMAV_X(ftype, name, unit, doc, ...) put(name, l, p.name);
    FWMAV_PARAM_FIELDS(FWMAV_X)
#undef FWMAV_X
    for (int e = 0; e < kNumEffects; ++e) {
      effects.on[e].set(l, (double)p.effects.on[e]);
      effects.p0[e].set(l, p.effects.p0[e]);
      effects.p1[e].set(l, p.effects.p1[e]);
    }
    if (l == 0) max_strips = max_dampers = max_contacts = 0;
    max_strips = std::max(max_strips, p.n_strips);
    max_dampers = std::max(max_dampers, p.n_damper_plates);
    max_contacts = std::max(max_contacts, p.n_contacts);
  }
};

template <class T>
struct LaneDrive {
  T sine;  // 1: DriveMode::Sine, 0: the voltage v_raw (raw volts or the current loop's held voltage)
  T vpp[2], vb[2], freq[2], phase[2], v_raw[2], wind[3];
  void set_lane(int l, const Drive& d) {
    sine.set(l, d.mode == DriveMode::Sine ? 1.0 : 0.0);
    for (int m = 0; m < 2; ++m) {
      vpp[m].set(l, d.vpp[m]); vb[m].set(l, d.vb[m]); freq[m].set(l, d.freq[m]);
      phase[m].set(l, d.phase[m]); v_raw[m].set(l, d.v_raw[m]);
    }
    for (int j = 0; j < 3; ++j) wind[j].set(l, d.wind[j]);
  }
};

// Outputs of one derivative evaluation, per lane (the lane version of Outputs).
template <class T>
struct LaneOutputs {
  using M = typename T::Mask;
  T voltage[2], current[2], p_elec[2], p_aero, lc_force[3], lc_torque[3], wing_force[6], motor_torque[2];
  M contact;
  T contact_speed;
  M stopper;
  void get_lane(int l, Outputs& o) const {
    for (int m = 0; m < 2; ++m) {
      o.voltage[m] = voltage[m][l]; o.current[m] = current[m][l]; o.p_elec[m] = p_elec[m][l];
      o.motor_torque[m] = motor_torque[m][l];
    }
    o.p_aero = p_aero[l];
    for (int j = 0; j < 3; ++j) { o.lc_force[j] = lc_force[j][l]; o.lc_torque[j] = lc_torque[j][l]; }
    for (int j = 0; j < 6; ++j) o.wing_force[j] = wing_force[j][l];
    o.contact = contact[l];
    o.contact_speed = contact_speed[l];
    o.stopper = stopper[l];
  }
};

// The pitch stoppers' contact state per wing held over a substep in the lanes `hold` (the engine's
// event handling, engine.cpp); elsewhere the contact rule decides at each state.
template <class T>
struct StopperRegime {
  typename T::Mask hold;
  typename T::Mask contact[2];
};

// Fills the derived members of p after its lanes are set.
template <class T>
void prepare_lanes(LaneParams<T>& p);

// The equations of motion over a lane group (cpp/src/dynamics.cpp, instantiated for Pack<1> and
// Pack<kLanes>). x, dx: sx::kN packs.
template <class T>
void derivative_lanes(const LaneParams<T>& p, const LaneDrive<T>& d, T t, const T* x, const T wake_t_rev[2], T* dx,
                      LaneOutputs<T>& out, const StopperRegime<T>* rg = nullptr);
// The stoppers' contact rule at state x, per wing (plate wings with stoppers on, penetrating and
// pushing), with the penetration ex = |phi| - phi_stop and the push k ex + c sign(phi) phidot [N m].
template <class T>
T stopper_damping_lanes(const LaneParams<T>& p);  // the stoppers' damping c [N m s/rad]
template <class T>
void stopper_contact_lanes(const LaneParams<T>& p, const T* x, typename T::Mask contact[2], T ex[2], T push[2]);
template <class T>
T mechanical_energy_lanes(const LaneParams<T>& p, const T* x);
template <class T>
T motor_current_lanes(const LaneParams<T>& p, const T* x, int m, T v);
template <class T>
T commanded_voltage_lanes(const LaneParams<T>& p, const LaneDrive<T>& d, const T* x, int m);
template <class T>
void prescribed_kinematics_lanes(const LaneParams<T>& p, T t, T th[3], T ph[3]);
template <class T>
T current_loop_update_lanes(T v_cmd, T r_nominal, T i_meas, T kp, T ki, T v_supply, T dt, T& integral, T& i_ref);

}  // namespace fwmav
