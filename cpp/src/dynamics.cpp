// Equations of motion of one vehicle (see docs/model.md for the derivation), written once over a
// lane type T = Pack<W> (cpp/include/fwmav/pack.hpp): lane l of every value belongs to vehicle l of
// a lane group. Instantiated for Pack<1> (the scalar API of dynamics.hpp, and the engine's
// lanes = 1) and Pack<kLanes> (the engine's lane groups). Per-vehicle branches are lane masks:
// a term that applies to some lanes only is computed for the group and kept with select() where
// its mask is set; `if (any(mask))` skips it when no lane needs it. Both keep lane l's numbers
// independent of the other lanes, bit for bit.
#include "fwmav/dynamics.hpp"

// Eigen's AVX-512 reductions trip GCC 12's -Wmaybe-uninitialized inside the compiler's own
// intrinsics headers (the deliberate self-initialisation `__m256d __Y = __Y;` of _mm256_undefined_pd),
// reported at the intrinsic's location even though that is a system header. Silenced for the
// headers included here only; our own code below keeps every warning.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Dense>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#include <algorithm>
#include <cmath>

#include "fwmav/aero.hpp"
#include "fwmav/lanes.hpp"
#include "fwmav/thermal_lanes.hpp"

namespace fwmav {
namespace {

template <class T> using V3 = Eigen::Matrix<T, 3, 1>;
template <class T> using M3 = Eigen::Matrix<T, 3, 3>;
template <class T> using V10 = Eigen::Matrix<T, 10, 1>;
template <class T> using Msk = typename T::Mask;

template <class T> inline Msk<T> is_on(T flag) { return flag != T(0.0); }
template <class T, int R, int C>
inline Eigen::Matrix<T, R, C> select_m(Msk<T> m, const Eigen::Matrix<T, R, C>& a, const Eigen::Matrix<T, R, C>& b) {
  Eigen::Matrix<T, R, C> r;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) r(i, j) = select(m, a(i, j), b(i, j));
  return r;
}
template <class T> inline T effect_on_value(const LaneParams<T>& p, int e) { return p.effects.on[e]; }
template <class T> inline Msk<T> effect_on(const LaneParams<T>& p, int e) { return is_on(p.effects.on[e]); }

// Geometry of wing i (0 = left, sigma = +1; 1 = right, sigma = -1) in the body frame.
template <class T>
struct WingFrame {
  double sigma;
  V3<T> h;  // shaft point
  V3<T> a;  // flap axis (positive theta moves the wing forward)
  V3<T> s;  // outward span direction
  V3<T> b;  // pitch axis (= sigma * s)
  V3<T> t;  // forward stroke direction (= a x s)
  V3<T> c;  // chord direction, leading edge -> trailing edge
  V3<T> n;  // plate normal (= b x c)
  M3<T> R;  // columns s, c, n: wing coordinates -> body
};

// The flap axis of wing i in the body frame, (0, 0, -sigma): fixed (the shaft is fixed in the body).
template <class T>
inline V3<T> flap_axis(int i) { return V3<T>(T(0.0), T(0.0), T(i == 0 ? -1.0 : 1.0)); }

template <class T>
void wing_frame(const LaneParams<T>& p, int i, T th, T ph, WingFrame<T>& w) {  // filled in place
  w.sigma = (i == 0) ? 1.0 : -1.0;
  w.h = V3<T>(p.hinge[0], w.sigma * p.hinge[1], p.hinge[2]);
  T ct, st, cp, sp;
  sincos(th, st, ct);
  sincos(ph, sp, cp);
  w.a = flap_axis<T>(i);
  w.s = V3<T>(st, w.sigma * ct, T(0.0));
  w.b = w.sigma * w.s;
  w.t = V3<T>(ct, -w.sigma * st, T(0.0));
  w.c = V3<T>(-sp * ct, w.sigma * sp * st, -cp);
  w.n = V3<T>(-cp * ct, w.sigma * cp * st, sp);
  w.R.col(0) = w.s;
  w.R.col(1) = w.c;
  w.R.col(2) = w.n;
}

template <class T>
M3<T> sym3(const std::array<T, 6>& I) {
  M3<T> m;
  m << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
  return m;
}

template <class T>
M3<T> quat_to_R(const T* q) {
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  M3<T> R;
  R << 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
      2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
      2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y);
  return R;
}

// Angular velocity of wing i relative to the body (Om), its part of the angular acceleration at
// u' = 0 (Omd0) and the wing's total angular velocity (omw).
template <class T>
struct WingRates {
  V3<T> Om, Omd0, omw;
};

template <class T>
struct Kin {
  WingFrame<T> w[2];
  WingRates<T> wr[2];
  T th[2], ph[2], thd[2], phd[2];
  V3<T> v, om, gB, windB;
  M3<T> Rq;
  V10<T> u;
};

// Gearbox efficiency, lowered by the gearbox_wear effect.
template <class T>
T gearbox_efficiency(const LaneParams<T>& p) {
  return p.gear_eff * select(effect_on(p, effect::gearbox_wear), T(1.0) - p.effects.p0[effect::gearbox_wear], T(1.0));
}

// Rigid-body mass matrix M (by blocks, MassMatrix in lanes.hpp), velocity terms h and gravity
// forces G (generalized, 10 DOF). Each rigid part enters through the partials of its velocity and
// angular velocity with respect to the speeds it depends on: the body's six, and for a wing part
// also that wing's flap and pitch rates (c1, c2 for a point, a, b for a rotation). Only the lower
// triangle of M is summed. Wing = false: a part of the body (no wing partials).

// Point mass m at body position pc: its entries of M.
template <bool Wing, class T>
inline void point_mass_M(MassMatrix<T>& M, int i, T m, const V3<T>& pc, const V3<T>& c1, const V3<T>& c2) {
  for (int j = 0; j < 3; ++j) M.a(j, j) += m;
  // omega rows, v columns: m [pc]x
  M.a(3, 1) += m * -pc.z(); M.a(3, 2) += m * pc.y();
  M.a(4, 0) += m * pc.z();  M.a(4, 2) += m * -pc.x();
  M.a(5, 0) += m * -pc.y(); M.a(5, 1) += m * pc.x();
  // omega block: m (|pc|^2 I - pc pc^T)
  const T pp = pc.squaredNorm();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < r; ++c) M.a(3 + r, 3 + c) += m * -(pc(r) * pc(c));
    M.a(3 + r, 3 + r) += m * (pp - pc(r) * pc(r));
  }
  if constexpr (Wing) {
    const V3<T> pc1 = pc.cross(c1), pc2 = pc.cross(c2);
    for (int j = 0; j < 3; ++j) {
      M.C[i][0][j] += m * c1(j); M.C[i][0][3 + j] += m * pc1(j);
      M.C[i][1][j] += m * c2(j); M.C[i][1][3 + j] += m * pc2(j);
    }
    M.D[i][0] += m * c1.dot(c1);
    M.D[i][1] += m * c1.dot(c2);
    M.D[i][2] += m * c2.dot(c2);
  }
}

// The same point mass's velocity terms (ma0 = m times its acceleration at u' = 0) and the applied
// force f at the point (gravity).
template <bool Wing, class T>
inline void point_mass_h(V10<T>& h, V10<T>& G, int i, const V3<T>& pc, const V3<T>& c1, const V3<T>& c2,
                         const V3<T>& ma0, const V3<T>& f) {
  h.template segment<3>(0) += ma0; h.template segment<3>(3) += pc.cross(ma0);
  G.template segment<3>(0) += f; G.template segment<3>(3) += pc.cross(f);
  if constexpr (Wing) {
    h(6 + 2 * i) += c1.dot(ma0); h(7 + 2 * i) += c2.dot(ma0);
    G(6 + 2 * i) += c1.dot(f); G(7 + 2 * i) += c2.dot(f);
  }
}

// Rotational inertia I (about the part's CoM, body axes) with angular partials [I3, a, b]: its
// entries of M.
template <bool Wing, class T>
inline void rot_inertia_M(MassMatrix<T>& M, int i, const M3<T>& I, const V3<T>& a, const V3<T>& b) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c <= r; ++c) M.a(3 + r, 3 + c) += I(r, c);
  if constexpr (Wing) {
    const V3<T> Ia = I * a, Ib = I * b;
    for (int j = 0; j < 3; ++j) { M.C[i][0][3 + j] += Ia(j); M.C[i][1][3 + j] += Ib(j); }
    M.D[i][0] += a.dot(Ia);
    M.D[i][1] += a.dot(Ib);
    M.D[i][2] += b.dot(Ib);
  }
}

// Its velocity terms, tau0 = I alpha0 + omega_part x I omega_part.
template <bool Wing, class T>
inline void rot_inertia_h(V10<T>& h, int i, const V3<T>& a, const V3<T>& b, const V3<T>& tau0) {
  h.template segment<3>(3) += tau0;
  if constexpr (Wing) { h(6 + 2 * i) += a.dot(tau0); h(7 + 2 * i) += b.dot(tau0); }
}

// The hub's flap-only inertia about the shaft axis (plus the proof mass in that mode) [kg m^2].
template <class T>
inline T hub_inertia(const LaneParams<T>& p, int i) {
  const Msk<T> proof = p.wing_model[i] == T((double)static_cast<int>(WingModel::ProofMass));
  return p.hub_inertia + select(proof, p.proof_mass_inertia, T(0.0));
}

// The state-independent part of M (LaneParams::rigid_const, prepare_lanes): the core body, the
// hubs (rotating about the fixed shaft axis a) and the reflected rotor inertias (eq. 2.4, through
// the same, possibly worn, gearbox as the torque).
template <class T>
void rigid_constant_part(const LaneParams<T>& p, MassMatrix<T>& M) {
  M.set_zero();
  const V3<T> zero = V3<T>::Zero();
  const V3<T> pb(p.body_com[0], p.body_com[1], p.body_com[2]);
  point_mass_M<false>(M, 0, p.body_mass, pb, zero, zero);
  rot_inertia_M<false>(M, 0, sym3(p.body_inertia), zero, zero);
  for (int i = 0; i < 2; ++i) {
    const V3<T> a = flap_axis<T>(i);
    rot_inertia_M<true>(M, i, M3<T>(hub_inertia(p, i) * a * a.transpose()), a, zero);
    M.D[i][0] += gearbox_efficiency(p) * p.gear_ratio * p.gear_ratio * p.J_m;
  }
}

// Rigid-body mass matrix M, velocity terms h and gravity forces G at the kinematics k. A part a
// lane does not have (the plate of a proof-mass wing) enters that lane with zero mass and inertia.
template <class T>
void assemble_rigid(const LaneParams<T>& p, const Kin<T>& k, MassMatrix<T>& M, V10<T>& h, V10<T>& G) {
  M = p.rigid_const;
  h.setZero();
  G.setZero();
  const V3<T>& v = k.v;
  const V3<T>& om = k.om;
  const V3<T> zero = V3<T>::Zero();
  // core body (with dampers folded in by the Python layer): its entries of M are constant
  {
    const V3<T> pb(p.body_com[0], p.body_com[1], p.body_com[2]);
    const M3<T> I = sym3(p.body_inertia);
    point_mass_h<false>(h, G, 0, pb, zero, zero, V3<T>(p.body_mass * (om.cross(v) + om.cross(om.cross(pb)))),
                        V3<T>(p.body_mass * k.gB));
    rot_inertia_h<false>(h, 0, zero, zero, om.cross(I * om));
  }
  for (int i = 0; i < 2; ++i) {
    const WingFrame<T>& w = k.w[i];
    const V3<T> &Om = k.wr[i].Om, &Omd0 = k.wr[i].Omd0;
    const Msk<T> proof = p.wing_model[i] == T((double)static_cast<int>(WingModel::ProofMass));
    // hub: flap-only inertia Jh a a^T about the shaft axis a = (0, 0, -sigma) (its entries of M are
    // constant). Its velocity terms omh x (Jh a a^T omh), omh = om + thetadot a (the other term,
    // Jh a a^T (om x thetadot a), vanishes: om x a has no z component), have no z component, so
    // none on the flap rate either.
    {
      const T Jz = hub_inertia(p, i) * (om.z() - w.sigma * k.thd[i]);  // Jh omh_z
      h(3) += Jz * om.y();
      h(4) -= Jz * om.x();
    }
    const Msk<T> plate = !proof && p.wing_mass > T(0.0);
    if (any(plate)) {
      // wing plate (zero mass and inertia in the lanes without one)
      const bool all_plate = all(plate);
      const T mw = all_plate ? p.wing_mass : select(plate, p.wing_mass, T(0.0));
      const V3<T> d = w.R * V3<T>(p.wing_com[0], p.wing_com[1], p.wing_com[2]);
      const V3<T> pc = w.h + d;
      const V3<T> a0 = om.cross(v) + om.cross(om.cross(pc)) + 2.0 * om.cross(Om.cross(d)) +
                       Omd0.cross(d) + Om.cross(Om.cross(d));
      const V3<T> al0 = Omd0 + om.cross(Om);
      const V3<T> c1(w.sigma * d.y(), -w.sigma * d.x(), T(0.0)), c2 = w.b.cross(d);  // a x d, b x d
      point_mass_M<true>(M, i, mw, pc, c1, c2);
      point_mass_h<true>(h, G, i, pc, c1, c2, V3<T>(mw * a0), V3<T>(mw * k.gB));
      // rotational inertia I = R I_w R^T (body axes) with angular partials a (flap) and b = sigma s
      // (pitch): with RI = R I_w, I b = sigma RI e_1 (R^T s = e_1), b.I b = I_w(0, 0), I a = -sigma
      // I e_3
      M3<T> Iw = sym3(p.wing_inertia);
      if (!all_plate) Iw = select_m<T, 3, 3>(plate, Iw, M3<T>::Zero());
      const M3<T> RI = w.R * Iw;
      M3<T> I;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c <= r; ++c) {
          I(r, c) = RI(r, 0) * w.R(c, 0) + RI(r, 1) * w.R(c, 1) + RI(r, 2) * w.R(c, 2);
          I(c, r) = I(r, c);
        }
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c <= r; ++c) M.a(3 + r, 3 + c) += I(r, c);
      for (int j = 0; j < 3; ++j) {
        M.C[i][0][3 + j] += -w.sigma * I(j, 2);
        M.C[i][1][3 + j] += w.sigma * RI(j, 0);
      }
      M.D[i][0] += I(2, 2);
      M.D[i][1] += -RI(2, 0);  // a . I b = -sigma (sigma RI(2, 0))
      M.D[i][2] += Iw(0, 0);
      const V3<T> omw = k.wr[i].omw;
      rot_inertia_h<true>(h, i, w.a, w.b, V3<T>(I * al0 + omw.cross(I * omw)));
    }
  }
}

// u^T M u (twice the kinetic energy).
template <class T>
T mass_quadratic_form(const MassMatrix<T>& M, const V10<T>& u) {
  T s(0.0);
  for (int r = 0; r < 6; ++r) {
    s += M.a(r, r) * u(r) * u(r);
    for (int c = 0; c < r; ++c) s += 2.0 * M.a(r, c) * u(r) * u(c);
  }
  for (int i = 0; i < 2; ++i) {
    const T uf = u(6 + 2 * i), up = u(7 + 2 * i);
    for (int c = 0; c < 6; ++c) s += 2.0 * (M.C[i][0][c] * uf + M.C[i][1][c] * up) * u(c);
    s += M.D[i][0] * uf * uf + 2.0 * M.D[i][1] * uf * up + M.D[i][2] * up * up;
  }
  return s;
}

// Spring stiffness at deflection th: K_s, stiffer coiling than uncoiling with spring_asymmetry (sec. 5.2).
template <class T>
T spring_stiffness(const LaneParams<T>& p, T th) {
  const T a = p.effects.p0[effect::spring_asymmetry];
  return p.K_s * select(effect_on(p, effect::spring_asymmetry),
                        select(th >= T(0.0), T(1.0) + 0.5 * a, T(1.0) - 0.5 * a), T(1.0));
}

template <class T>
T spring_torque(const LaneParams<T>& p, T th) {
  const auto& e = p.effects;
  const T K = spring_stiffness(p, th);
  T tau = -K * th;
  const T ex = abs(th) - e.p0[effect::spring_deflection_limit];
  const Msk<T> lim = effect_on(p, effect::spring_deflection_limit) && ex > T(0.0);
  tau = select(lim, tau - e.p1[effect::spring_deflection_limit] * p.K_s * ex * select(th > T(0.0), T(1.0), T(-1.0)), tau);
  return tau;
}

template <class T>
T spring_energy(const LaneParams<T>& p, T th) {
  const auto& e = p.effects;
  const T K = spring_stiffness(p, th);
  T E = 0.5 * K * th * th;
  const T ex = abs(th) - e.p0[effect::spring_deflection_limit];
  const Msk<T> lim = effect_on(p, effect::spring_deflection_limit) && ex > T(0.0);
  E = select(lim, E + 0.5 * e.p1[effect::spring_deflection_limit] * p.K_s * ex * ex, E);
  return E;
}

template <class T>
T restitution_damping_ratio(T e) {
  e = clamp(e, T(1e-6), T(1.0));
  const T l = log(e);
  return -l / sqrt(kPi * kPi + l * l);
}

// Stopper contact law on the pitch DOF (penalty contact, pushes only): penetration ex = |phi| -
// phi_stop and the spring-damper's push k ex + c sign(phi) phidot along -sign(phi). The stopper
// touches where ex > 0 and push > 0 (the contact rule); its torque is then -sign(phi) push.
// The stoppers' damping c = 2 zeta sqrt(k_stop I_pitch), zeta from the restitution (or the
// stopper_rebound effect's): a parameter, computed once per lane group (prepare_lanes).
template <class T>
T stopper_damping_of(const LaneParams<T>& p) {
  const T e = select(effect_on(p, effect::stopper_rebound), p.effects.p0[effect::stopper_rebound], p.e_stop);
  return 2.0 * restitution_damping_ratio(e) * sqrt(p.k_stop * max(p.pitch_inertia, T(1e-30)));
}
template <class T>
T stopper_damping(const LaneParams<T>& p) { return p.stop_c; }

template <class T>
T stopper_push(const LaneParams<T>& p, T ph, T phd, T& ex) {
  ex = abs(ph) - p.phi_stop;
  const T c = stopper_damping(p);
  const T sg = select(ph > T(0.0), T(1.0), T(-1.0));
  return p.k_stop * ex + c * sg * phd;
}

// Stopper torque; sets `contact` in the lanes where a stopper touches. held (engine, lanes
// rg->hold): the contact state is not taken from the rule at this state but held over the substep
// (the engine switches it at located events, engine.cpp), so that the torque is a smooth function
// of the state within a substep: the rule's switch (the damper's push jumps from 0 to c |phidot|
// at the touch-down) would cut RK4 to first order.
template <class T>
T stopper_torque(const LaneParams<T>& p, T ph, T phd, Msk<T>& contact, const Msk<T>* hold, const Msk<T>* held) {
  T ex;
  const Msk<T> near = is_on(p.stoppers_on) && abs(ph) > p.phi_stop;
  if (!hold && !any(near)) return T(0.0);
  const T push = stopper_push(p, ph, phd, ex);
  Msk<T> on = is_on(p.stoppers_on) && ex > T(0.0) && push > T(0.0);
  if (hold) on = select(*hold, *held, on);
  if (!any(on)) return T(0.0);
  contact = contact || on;
  const T sg = select(ph > T(0.0), T(1.0), T(-1.0));
  return select(on, -sg * push, T(0.0));
}

template <class T>
void fill_kinematics(const LaneParams<T>& p, const LaneDrive<T>& d, T t, const T* x, Kin<T>& k, T thdd_presc[2],
                     T phdd_presc[2]) {
  const Msk<T> presc = p.mode == T((double)static_cast<int>(Mode::Prescribed));
  const Msk<T> clamped = p.mode != T((double)static_cast<int>(Mode::Free));
  T th[3] = {0.0, 0.0, 0.0}, ph[3] = {0.0, 0.0, 0.0};
  if (any(presc)) prescribed_kinematics_lanes(p, t, th, ph);
  for (int i = 0; i < 2; ++i) {
    const Msk<T> proof = p.wing_model[i] == T((double)static_cast<int>(WingModel::ProofMass));
    k.th[i] = select(presc, th[0], x[sx::kTheta + i]);
    k.thd[i] = select(presc, th[1], x[sx::kThetaDot + i]);
    k.ph[i] = select(presc, ph[0], select(proof, T(0.0), x[sx::kPhi + i]));
    k.phd[i] = select(presc, ph[1], select(proof, T(0.0), x[sx::kPhiDot + i]));
    thdd_presc[i] = select(presc, th[2], T(0.0));
    phdd_presc[i] = select(presc, ph[2], T(0.0));
    wing_frame(p, i, k.th[i], k.ph[i], k.w[i]);
  }
  for (int j = 0; j < 3; ++j) {
    k.v(j) = select(clamped, T(0.0), x[sx::kVel + j]);
    k.om(j) = select(clamped, T(0.0), x[sx::kOmega + j]);
  }
  k.Rq = quat_to_R(x + sx::kQuat);
  const V3<T> g = k.Rq.transpose() * V3<T>(T(0.0), T(0.0), -p.g);
  for (int j = 0; j < 3; ++j) k.gB(j) = select(is_on(p.gravity_on), g(j), T(0.0));
  k.windB = k.Rq.transpose() * V3<T>(d.wind[0], d.wind[1], d.wind[2]);
  k.u << k.v, k.om, k.thd[0], k.phd[0], k.thd[1], k.phd[1];
  for (int i = 0; i < 2; ++i) {
    const WingFrame<T>& w = k.w[i];
    WingRates<T>& r = k.wr[i];
    r.Om = k.thd[i] * w.a + k.phd[i] * w.b;
    r.Omd0 = k.phd[i] * k.thd[i] * w.a.cross(w.b);
    r.omw = k.om + r.Om;
  }
}

}  // namespace

template <class T>
T commanded_voltage_lanes(const LaneParams<T>& p, const LaneDrive<T>& d, const T* x, int m) {
  T sn, cs;
  sincos(x[sx::kDrivePhase + m] + d.phase[m], sn, cs);
  const T uin = 0.5 * d.vpp[m] * sn + d.vb[m];
  return clamp((uin - 2.5) / 2.5, T(-1.0), T(1.0)) * p.V_supply;  // motor driver (sec. 4.6.5)
}

template <class T>
T motor_current_lanes(const LaneParams<T>& p, const T* x, int m, T v) {
  const T V = clamp(v, -p.V_supply, p.V_supply);
  const T I = (V - p.k_a[m] * p.gear_ratio * x[sx::kThetaDot + m]) / winding_resistance_lanes(p, x[sx::kTw + m]);
  return select(is_on(p.motor_connected), I, T(0.0));
}

template <class T>
T current_loop_update_lanes(T v_cmd, T r_nominal, T i_meas, T kp, T ki, T v_supply, T dt, T& integral, T& i_ref) {
  i_ref = v_cmd / r_nominal;  // Ohm's law with the nominal resistance (sec. 6.2)
  const T e = i_ref - i_meas;
  const T trial = integral + e * dt;
  const T v_trial = v_cmd + kp * e + ki * trial;
  // anti-windup by conditional integration: no integration while the output would saturate in the
  // direction the error pushes it
  const Msk<T> hold = (v_trial > v_supply && e > T(0.0)) || (v_trial < -v_supply && e < T(0.0));
  integral = select(hold, integral, trial);
  return select(hold, clamp(v_cmd + kp * e + ki * integral, -v_supply, v_supply), clamp(v_trial, -v_supply, v_supply));
}

template <class T>
void prescribed_kinematics_lanes(const LaneParams<T>& p, T t, T th[3], T ph[3]) {
  const T w = 2.0 * kPi * p.pk_freq;
  T s, c;
  sincos(w * t, s, c);
  th[0] = p.pk_theta_mean + p.pk_theta_amp * s;
  th[1] = p.pk_theta_amp * w * c;
  th[2] = -p.pk_theta_amp * w * w * s;
  // phi = A tanh(kappa cos(wt)) / tanh(kappa): pitched back (phi > 0) on the forward stroke.
  const T kap = p.pk_phi_sharpness;
  const T A = p.pk_phi_amp / tanh(kap);
  const T Th = tanh(kap * c);
  const T sech2 = 1.0 - Th * Th;
  const T cd = -w * s, cdd = -w * w * c;  // derivatives of cos(wt)
  ph[0] = A * Th;
  ph[1] = A * sech2 * kap * cd;
  ph[2] = A * kap * (sech2 * cdd - 2.0 * Th * sech2 * kap * cd * cd);
}

namespace {

// ---- The force groups of derivative(), one function each, in the order derivative() applies
// them (docs/model.md names the equation of each). Each adds its generalized forces to Q (and, for
// the added mass, to M and h) over plain values: the parameters, the kinematics k, the state x.

template <class T>
struct BladeElementInputs {
  T Lf, Df;       // twist_lift_factor's lift and drag factors (L_correct, D_correct of Table 4.6; 1 when off)
  T wake;         // wake_capture gain on the translational force (1 when off)
  Msk<T> wing;    // lanes where this wing has aerodynamics (aero on, plate model)
};

// Blade elements of wing i (eq. 2.8-2.10): lift/drag and rotational force per spanwise strip.
// Adds the wing's total force and moment about its hinge to Q, the aerodynamic power to p_aero,
// and returns the total force in Ftot. Lanes outside in.wing, and strips beyond a lane's
// n_strips, contribute nothing. (The strips' added-mass moments and their constant factors depend
// on the parameters only: LaneParams::strip_*, prepared once per lane group by prepare_lanes.)
//
// A strip's air velocity enters only through its normal and chordwise components vn, vc (the
// spanwise part is dropped), and both are affine in the span r: vn = n.v0 + r n.v1. Its force lies
// in the plate's normal-chord plane, F_j = Fn_j n + Fc_j c: the translational force f = -sign(vn)
// F_tr along n (Fc = 0) and the rotational one along n; with twist_lift_factor, f's drag part
// along the strip's velocity e_d = (vn n + vc c) / U_t is scaled by D_f and the rest by L_f
// (sec. 4.7.1, Table 4.6), which is Fn = L_f f + k vn^2 - F_rot, Fc = k vn vc with
// k = (D_f - L_f) f / U_t^2 (k = 0 without the effect, where L_f = D_f = 1). So the strip loop
// works on lane values alone, and the wing's force, moment about the hinge and power are sums of
// Fn_j, Fc_j (times 1, r_j, z_j) times per-wing vectors: moment sum (r_j s + z_j c) x F_j.
template <class T>
void blade_element_forces(const LaneParams<T>& p, const Kin<T>& k, int i, const WingRates<T>& wr,
                          const BladeElementInputs<T>& in, V10<T>& Q, V3<T>& Ftot_out, T& p_aero) {
  const WingFrame<T>& w = k.w[i];
  // air-relative velocity of the axis point at span r: v0 + r v1
  const V3<T> v0e = k.v + k.om.cross(w.h) - k.windB;
  const V3<T> v1e = k.om.cross(w.s) + k.thd[i] * w.a.cross(w.s);
  const V3<T> wce = wr.omw.cross(w.c);  // velocity per unit chordwise offset
  const T prate = k.phd[i] + w.b.dot(k.om);  // pitch rate of the plate relative to the air
  const T n0 = w.n.dot(v0e), n1 = w.n.dot(v1e), c0 = w.c.dot(v0e), c1 = w.c.dot(v1e);
  const T nwc = w.n.dot(wce), cwc = w.c.dot(wce);
  const T dLf = in.Df - in.Lf;
  // sums over the strips: Fn, Fc, r Fn, r Fc, z Fn and the power F . (v + z w x c)
  T sFn(0.0), sFc(0.0), sFnr(0.0), sFcr(0.0), sFnz(0.0), pw(0.0);
  for (int j = 0; j < p.max_strips; ++j) {
    const Msk<T> strip = in.wing && T((double)j) < p.n_strips;
    const T r = p.strip_r[j];
    const T vn = n0 + r * n1, vc = c0 + r * c1;
    const T Ut2 = vn * vn + vc * vc;
    const T Ut = sqrt(Ut2);  // speed without the spanwise part
    const Msk<T> flow = strip && Ut > T(1e-12);
    if (!any(flow)) continue;
    const T zc = p.strip_zc[j];
    const T alpha = atan2_pos(abs(vn), abs(vc));
    T CL, CD;
    lift_drag_coefficients(alpha, CL, CD);
    const T iUt = 1.0 / Ut;
    const T U = Ut + prate * p.strip_zm[j] * vn * iUt;  // eq. 2.9
    const T f = select(vn >= T(0.0), T(-1.0), T(1.0)) * (p.strip_q[j] * U * U * sqrt(CL * CL + CD * CD) * in.wake);
    const T Frot = p.strip_rot[j] * Ut * prate;
    const T kd = dLf * f * (iUt * iUt);
    const T Fn = select(flow, in.Lf * f + kd * vn * vn - Frot, T(0.0));  // eq. 2.8, 2.10
    const T Fc = select(flow, kd * vn * vc, T(0.0));
    sFn += Fn;
    sFc += Fc;
    sFnr += Fn * r;
    sFcr += Fc * r;
    sFnz += Fn * zc;
    pw += Fn * (vn + zc * nwc) + Fc * (vc + zc * cwc);
  }
  const V3<T> Ftot = sFn * w.n + sFc * w.c;
  const V3<T> Mhv = sFnr * w.s.cross(w.n) + sFcr * w.s.cross(w.c) + sFnz * w.c.cross(w.n);
  p_aero = select(in.wing, p_aero - pw, p_aero);
  Ftot_out = Ftot;
  const V3<T> Qm = w.h.cross(Ftot) + Mhv;
  for (int j = 0; j < 3; ++j) {
    Q(j) = select(in.wing, Q(j) + Ftot(j), Q(j));
    Q(3 + j) = select(in.wing, Q(3 + j) + Qm(j), Q(3 + j));
  }
  Q(6 + 2 * i) = select(in.wing, Q(6 + 2 * i) + w.a.dot(Mhv), Q(6 + 2 * i));
  Q(7 + 2 * i) = select(in.wing, Q(7 + 2 * i) + w.b.dot(Mhv), Q(7 + 2 * i));
}

// Wake capture (sec. 2.3): the translational force of wing i is raised after its last stroke
// reversal at t_rev, decaying over a fraction of the period.
template <class T>
T wake_capture_gain(const LaneParams<T>& p, const LaneDrive<T>& d, T t, T t_rev, int i, Msk<T> presc) {
  const auto& ef = p.effects;
  const Msk<T> on = effect_on(p, effect::wake_capture);
  if (!any(on)) return T(1.0);
  const T f = select(presc, p.pk_freq, max(d.freq[i], T(1e-3)));
  const T tau = max(ef.p1[effect::wake_capture] / f, T(1e-6));
  return select(on, 1.0 + ef.p0[effect::wake_capture] * exp(-max(t - t_rev, T(0.0)) / tau), T(1.0));
}

// Added mass of wing i (eq. 2.11): -m_a a_n n at each strip's mid-chord point. a_n is affine in the
// strip position, so the strips enter M and h through their 3x3 moment matrix Wm (docs/model.md,
// "Added mass"). Keeps B, E and the strips' total added mass for the wing-force output. Lanes
// without aerodynamics on this wing have Wm = 0 and so add nothing.
template <class T>
struct AddedMass {
  // the nonzero entries of B, the partials of the mid-chord normal velocity R_j = A0 + r_j A1 +
  // z_j A2 over the wing's local speeds [v, omega, thetadot_i, phidot_i] (8 x 3):
  //   column 0: (n, h x n, 0, 0), column 1: (0, -sigma c, n.t, 0), column 2: (0, b, n.(a x c), 1)
  T n[3], hn[3], mc[3], b[3], nt, nac;
  V3<T> E, W1;
  bool on = false;
  // B^T u for the wing's local speeds u
  V3<T> Bt(const T* u) const {
    return V3<T>(n[0] * u[0] + n[1] * u[1] + n[2] * u[2] + hn[0] * u[3] + hn[1] * u[4] + hn[2] * u[5],
                 mc[0] * u[3] + mc[1] * u[4] + mc[2] * u[5] + nt * u[6],
                 b[0] * u[3] + b[1] * u[4] + b[2] * u[5] + nac * u[6] + u[7]);
  }
};

template <class T>
void added_mass(const Kin<T>& k, int i, const WingRates<T>& wr, const T Wm[3][3], MassMatrix<T>& M, V10<T>& h,
                AddedMass<T>& am) {
  const WingFrame<T>& w = k.w[i];
  const V3<T> &Om = wr.Om, &Omd0 = wr.Omd0, &omw = wr.omw;
  const V3<T> hn = w.h.cross(w.n);
  for (int j = 0; j < 3; ++j) {
    am.n[j] = w.n(j); am.hn[j] = hn(j); am.mc[j] = -w.sigma * w.c(j); am.b[j] = w.b(j);
  }
  am.nt = w.n.dot(w.t);
  am.nac = w.n.dot(w.a.cross(w.c));
  // velocity part of the normal acceleration at the point h + d, affine in the offset d: e0 + g.d
  // (the terms of the acceleration and of the frame's rotation linear in d, written as g.d with
  // n.(a x (b x d)) = ((n x a) x b).d)
  const T e0 = w.n.dot(k.om.cross(k.v) + k.om.cross(k.om.cross(w.h))) + omw.cross(w.n).dot(k.v + k.om.cross(w.h) - k.windB);
  const V3<T> nom = w.n.cross(k.om), nOm = w.n.cross(Om);
  const V3<T> g = nom.cross(k.om + 2.0 * Om) + nOm.cross(Om) + w.n.cross(Omd0) + omw.cross(w.n).cross(omw);
  const V3<T> E(e0, g.dot(w.s), g.dot(w.c));
  // B W (8 x 3), by B's nonzero entries
  T BW[8][3];
  for (int a = 0; a < 3; ++a) {
    for (int r = 0; r < 3; ++r) BW[r][a] = am.n[r] * Wm[0][a];
    for (int r = 0; r < 3; ++r) BW[3 + r][a] = am.hn[r] * Wm[0][a] + am.mc[r] * Wm[1][a] + am.b[r] * Wm[2][a];
    BW[6][a] = am.nt * Wm[1][a] + am.nac * Wm[2][a];
    BW[7][a] = Wm[2][a];
  }
  // B W B^T (lower triangle) into the blocks of M (local rows 0..5: the body, 6, 7: wing i's flap
  // and pitch), B W E into h; column c of B^T has B's row c: (n_c, 0, 0) for c < 3
  const auto bwb_v = [&](int r, int c) { return T(BW[r][0] * am.n[c]); };                       // c < 3
  const auto bwb_w = [&](int r, int c) {                                                          // c = 3..5
    return T(BW[r][0] * am.hn[c] + BW[r][1] * am.mc[c] + BW[r][2] * am.b[c]);
  };
  const auto bwb_f = [&](int r) { return T(BW[r][1] * am.nt + BW[r][2] * am.nac); };             // c = 6
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c <= r; ++c) M.a(r, c) += bwb_v(r, c);
  for (int r = 3; r < 6; ++r) {
    for (int c = 0; c < 3; ++c) M.a(r, c) += bwb_v(r, c);
    for (int c = 3; c <= r; ++c) M.a(r, c) += bwb_w(r, c - 3);
  }
  for (int q = 0; q < 2; ++q) {
    for (int c = 0; c < 3; ++c) M.C[i][q][c] += bwb_v(6 + q, c);
    for (int c = 0; c < 3; ++c) M.C[i][q][3 + c] += bwb_w(6 + q, c);
  }
  M.D[i][0] += bwb_f(6);
  M.D[i][1] += bwb_f(7);
  M.D[i][2] += BW[7][2];
  const int idx[8] = {0, 1, 2, 3, 4, 5, 6 + 2 * i, 7 + 2 * i};
  for (int r = 0; r < 8; ++r) h(idx[r]) += BW[r][0] * E(0) + BW[r][1] * E(1) + BW[r][2] * E(2);
  am.E = E;
  am.W1 = V3<T>(Wm[0][0], Wm[1][0], Wm[2][0]);  // sum of m_j e_j
  am.on = true;
}

// Stroke-plane compliance (sec. 2.4, effect stroke_plane_compliance): vertical heave of each wing
// driven by its lift; the heaving wing's inertial force acts on the body. Writes the heave rates.
template <class T>
void stroke_plane_heave(const LaneParams<T>& p, const T* x, const Kin<T>& k, const V3<T> wingF[2], V10<T>& Q, T* dx) {
  const auto& ef = p.effects;
  const Msk<T> heave_on = effect_on(p, effect::stroke_plane_compliance) && p.wing_mass > T(0.0);
  T heave_acc[2] = {T(0.0), T(0.0)};
  if (any(heave_on)) {
    const T wn = 2.0 * kPi * ef.p0[effect::stroke_plane_compliance];
    for (int i = 0; i < 2; ++i) {
      const T z = x[sx::kHeave + i], zd = x[sx::kHeaveDot + i];
      const T Fz = wingF[i].z();
      heave_acc[i] = select(heave_on, Fz / p.wing_mass - wn * wn * z - 2.0 * ef.p1[effect::stroke_plane_compliance] * wn * zd,
                            T(0.0));
      const V3<T> Fh(T(0.0), T(0.0), -p.wing_mass * heave_acc[i]);  // inertial force of the heaving wing
      const V3<T> Mh = k.w[i].h.cross(Fh);
      for (int j = 0; j < 3; ++j) {
        Q(j) = select(heave_on, Q(j) + Fh(j), Q(j));
        Q(3 + j) = select(heave_on, Q(3 + j) + Mh(j), Q(3 + j));
      }
    }
  }
  for (int i = 0; i < 2; ++i) {
    dx[sx::kHeave + i] = select(heave_on, x[sx::kHeaveDot + i], T(0.0));
    dx[sx::kHeaveDot + i] = heave_acc[i];
  }
}

// Dampers (sec. 5.4): quadratic flat-plate drag at the plates' centres.
template <class T>
void damper_forces(const LaneParams<T>& p, const Kin<T>& k, V10<T>& Q) {
  for (int j = 0; j < p.max_dampers; ++j) {
    const Msk<T> on = T((double)j) < p.n_damper_plates;
    const V3<T> pc(p.damper_center[3 * j], p.damper_center[3 * j + 1], p.damper_center[3 * j + 2]);
    const V3<T> nd(p.damper_normal[3 * j], p.damper_normal[3 * j + 1], p.damper_normal[3 * j + 2]);
    const V3<T> vrel = k.v + k.om.cross(pc) - k.windB;
    const T vn = nd.dot(vrel);
    const V3<T> F = (-0.5 * p.rho * p.damper_cd * p.damper_area[j] * abs(vn) * vn) * nd;
    const V3<T> Mf = pc.cross(F);
    for (int a = 0; a < 3; ++a) {
      Q(a) = select(on, Q(a) + F(a), Q(a));
      Q(3 + a) = select(on, Q(3 + a) + Mf(a), Q(3 + a));
    }
  }
}

// Ground contact (free flight, lanes `free`): penalty normal force with regularised Coulomb
// friction per contact point. Reports contact and the largest normal approach speed.
template <class T>
void ground_forces(const LaneParams<T>& p, const T* x, const Kin<T>& k, Msk<T> free, V10<T>& Q, Msk<T>& contact,
                   T& contact_speed) {
  const V3<T> X(x[sx::kPos], x[sx::kPos + 1], x[sx::kPos + 2]);
  for (int j = 0; j < p.max_contacts; ++j) {
    const V3<T> pc(p.contact_points[3 * j], p.contact_points[3 * j + 1], p.contact_points[3 * j + 2]);
    const V3<T> pw = X + k.Rq * pc;
    const Msk<T> touch = free && T((double)j) < p.n_contacts && pw.z() < T(0.0);
    if (!any(touch)) continue;
    const V3<T> vw = k.Rq * (k.v + k.om.cross(pc));
    contact = contact || touch;
    contact_speed = select(touch, max(contact_speed, -vw.z()), contact_speed);
    const T Fn = max(T(0.0), -p.ground_k * pw.z() - p.ground_c * vw.z());
    const T vtx = vw.x(), vty = vw.y();
    const T vts = sqrt(vtx * vtx + vty * vty + 1e-4);  // 1 cm/s regularisation
    const V3<T> Fw(-p.ground_mu * Fn * vtx / vts, -p.ground_mu * Fn * vty / vts, Fn);
    const V3<T> FB = k.Rq.transpose() * Fw;
    const V3<T> MB = pc.cross(FB);
    for (int a = 0; a < 3; ++a) {
      Q(a) = select(touch, Q(a) + FB(a), Q(a));
      Q(3 + a) = select(touch, Q(3 + a) + MB(a), Q(3 + a));
    }
  }
}

// Actuator and driver of motor i (eq. 2.4, 6.1, sec. 4.6.5): terminal voltage, current and output
// torque at flap rate thd; eta the (possibly worn) gearbox efficiency. Writes the motor outputs
// and the drive oscillator's phase rate.
template <class T>
struct Motor {
  T I;      // current [A]
  T tau_m;  // output torque without the rotor inertia [N m]
};

template <class T>
Motor<T> actuator_and_driver(const LaneParams<T>& p, const LaneDrive<T>& d, const T* x, int i, T thd, T eta,
                             LaneOutputs<T>& out, T* dx) {
  // sine command, or raw volts / the voltage the current loop holds over this substep (engine)
  T V = select(is_on(d.sine), commanded_voltage_lanes(p, d, x, i), clamp(d.v_raw[i], -p.V_supply, p.V_supply));
  const T Rw = winding_resistance_lanes(p, x[sx::kTw + i]);
  const Msk<T> conn = is_on(p.motor_connected);
  const T I = select(conn, (V - p.k_a[i] * p.gear_ratio * thd) / Rw, T(0.0));
  V = select(conn, V, p.k_a[i] * p.gear_ratio * thd);  // open-circuit terminal voltage = back-EMF
  const T tau_m = eta * p.gear_ratio * p.k_a[i] * I - p.b_m[i] * thd;
  out.voltage[i] = V;
  out.current[i] = I;
  out.p_elec[i] = select(conn, V * I, T(0.0));
  out.motor_torque[i] = tau_m;
  dx[sx::kDrivePhase + i] = 2.0 * kPi * d.freq[i];
  return {I, tau_m};
}

// Flexure and stoppers on the pitch DOF (sec. 2.4, 5.3): -K_w phi - b_w phidot plus the stopper.
template <class T>
T flexure_and_stopper_torque(const LaneParams<T>& p, T ph, T phd, Msk<T>& stopper, const Msk<T>* hold,
                             const Msk<T>* held) {
  return -p.K_w * ph - p.b_w * phd + stopper_torque(p, ph, phd, stopper, hold, held);
}

// Thermal nodes of motor i (eq. 3.3-3.5) at current I, and its effective-speed filter.
template <class T>
void motor_thermal_rates(const LaneParams<T>& p, const T* x, int i, T I, T thd, T* dx) {
  T dTw, dTc;
  thermal_rates_lanes(p, I, x[sx::kOmegaEff + i], x[sx::kTw + i], x[sx::kTc + i], dTw, dTc);
  dx[sx::kTw + i] = dTw;
  dx[sx::kTc + i] = dTc;
  dx[sx::kOmegaEff + i] = (abs(thd) * 30.0 / kPi - x[sx::kOmegaEff + i]) / p.omega_filter_tau;
}

// Solves A y = b for a symmetric positive definite n x n A given by its packed lower triangle
// (MassMatrix::li), per lane, by A = L D L^T with unit lower L: one division per column and no
// square root (the factorization is on the derivative's critical path: everything after it waits
// for the accelerations). Written out for packs: Eigen's LDLT needs scalar comparisons.
template <class T, int n>
void spd_solve_packed(const T* A, const T* b, T* y) {
  constexpr auto li = MassMatrix<T>::li;
  T L[n * (n + 1) / 2];   // unit lower triangle (packed; its diagonal unused)
  T LD[n * (n + 1) / 2];  // L[i][k] * D[k], kept for the updates
  T inv_d[n];
#pragma GCC unroll 8
  for (int j = 0; j < n; ++j) {
    T d = A[li(j, j)];
#pragma GCC unroll 8
    for (int k = 0; k < j; ++k) d -= LD[li(j, k)] * L[li(j, k)];
    inv_d[j] = 1.0 / d;
#pragma GCC unroll 8
    for (int i = j + 1; i < n; ++i) {
      T a = A[li(i, j)];
#pragma GCC unroll 8
      for (int k = 0; k < j; ++k) a -= LD[li(i, k)] * L[li(j, k)];
      LD[li(i, j)] = a;  // L[i][j] D[j]
      L[li(i, j)] = a * inv_d[j];
    }
  }
#pragma GCC unroll 8
  for (int i = 0; i < n; ++i) {  // L z = b
    T s = b[i];
#pragma GCC unroll 8
    for (int k = 0; k < i; ++k) s -= L[li(i, k)] * y[k];
    y[i] = s;
  }
#pragma GCC unroll 8
  for (int i = 0; i < n; ++i) y[i] = y[i] * inv_d[i];  // D w = z
#pragma GCC unroll 8
  for (int i = n - 1; i >= 0; --i) {  // L^T y = w
    T s = y[i];
#pragma GCC unroll 8
    for (int k = i + 1; k < n; ++k) s -= L[li(k, i)] * y[k];
    y[i] = s;
  }
}

// Accelerations u' from M u' = rhs: the 10-DOF system in free flight, the two wing blocks with the
// body clamped (bench), the imposed ones in prescribed mode; proof-mass wings lock their pitch (its
// row and column of M the identity, its force zero). Each lane takes the solve of its mode.
//
// Free flight, by block elimination of the wings (M is an arrow, MassMatrix in lanes.hpp): with
// the wings' 2 x 2 blocks D_i inverted in closed form, the body's accelerations solve the 6 x 6
// Schur complement S = A - sum_i C_i^T D_i^-1 C_i (symmetric positive definite as M is),
//   S u_b = r_b - sum_i C_i^T D_i^-1 r_i,   then   u_i = D_i^-1 (r_i - C_i u_b).
// (Fewer operations than a dense 10 x 10 Cholesky, about a third by count; the engine's time per
// substep is measured in docs/performance.md.) The bench lanes' wing
// accelerations are the D_i^-1 r_i of the same step.
template <class T>
V10<T> solve_accelerations(const LaneParams<T>& p, Msk<T> free, Msk<T> presc, const MassMatrix<T>& M,
                           const V10<T>& rhs, const T thdd_p[2], const T phdd_p[2]) {
  V10<T> ud = V10<T>::Zero();
  const Msk<T> bench = !free && !presc;
  if (!any(free) && !any(bench)) {
    for (int i = 0; i < 2; ++i) { ud(6 + 2 * i) = thdd_p[i]; ud(7 + 2 * i) = phdd_p[i]; }
    return ud;
  }
  T Dw[2][3], Cw[2][2][6], rw[2][2];
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) Dw[i][j] = M.D[i][j];
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 6; ++c) Cw[i][r][c] = M.C[i][r][c];
      rw[i][r] = rhs(6 + 2 * i + r);
    }
    const Msk<T> locked = p.wing_model[i] == T((double)static_cast<int>(WingModel::ProofMass));
    if (any(locked)) {
      Dw[i][1] = select(locked, T(0.0), Dw[i][1]);
      Dw[i][2] = select(locked, T(1.0), Dw[i][2]);
      for (int c = 0; c < 6; ++c) Cw[i][1][c] = select(locked, T(0.0), Cw[i][1][c]);
      rw[i][1] = select(locked, T(0.0), rw[i][1]);
    }
  }
  // D_i^-1 (packed like D_i) and z_i = D_i^-1 r_i
  T Di[2][3], z[2][2];
  for (int i = 0; i < 2; ++i) {
    const T inv_det = 1.0 / (Dw[i][0] * Dw[i][2] - Dw[i][1] * Dw[i][1]);
    Di[i][0] = Dw[i][2] * inv_det;
    Di[i][1] = -Dw[i][1] * inv_det;
    Di[i][2] = Dw[i][0] * inv_det;
    z[i][0] = Di[i][0] * rw[i][0] + Di[i][1] * rw[i][1];
    z[i][1] = Di[i][1] * rw[i][0] + Di[i][2] * rw[i][1];
  }
  if (any(free)) {
    T Gw[2][2][6];  // D_i^-1 C_i
    for (int i = 0; i < 2; ++i)
      for (int c = 0; c < 6; ++c) {
        Gw[i][0][c] = Di[i][0] * Cw[i][0][c] + Di[i][1] * Cw[i][1][c];
        Gw[i][1][c] = Di[i][1] * Cw[i][0][c] + Di[i][2] * Cw[i][1][c];
      }
    T S[21], rb[6], ub[6];
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c <= r; ++c)
        S[MassMatrix<T>::li(r, c)] = M.a(r, c) - (Cw[0][0][r] * Gw[0][0][c] + Cw[0][1][r] * Gw[0][1][c]) -
                                     (Cw[1][0][r] * Gw[1][0][c] + Cw[1][1][r] * Gw[1][1][c]);
      rb[r] = rhs(r) - (Cw[0][0][r] * z[0][0] + Cw[0][1][r] * z[0][1]) - (Cw[1][0][r] * z[1][0] + Cw[1][1][r] * z[1][1]);
    }
    spd_solve_packed<T, 6>(S, rb, ub);
    for (int j = 0; j < 6; ++j) ud(j) = select(free, ub[j], T(0.0));
    for (int i = 0; i < 2; ++i)
      for (int r = 0; r < 2; ++r) {
        T g(0.0);
        for (int c = 0; c < 6; ++c) g += Gw[i][r][c] * ub[c];
        ud(6 + 2 * i + r) = select(free, z[i][r] - g, T(0.0));
      }
  }
  for (int i = 0; i < 2; ++i)
    for (int r = 0; r < 2; ++r) ud(6 + 2 * i + r) = select(bench, z[i][r], ud(6 + 2 * i + r));
  if (any(presc)) {
    ud(6) = select(presc, thdd_p[0], ud(6)); ud(7) = select(presc, phdd_p[0], ud(7));
    ud(8) = select(presc, thdd_p[1], ud(8)); ud(9) = select(presc, phdd_p[1], ud(9));
  }
  return ud;
}

// Load cell (clamped modes): the wrench the vehicle applies to the clamp, gravity tared.
template <class T>
void load_cell_wrench(Msk<T> free, const MassMatrix<T>& M, const V10<T>& h, const V10<T>& Q, const V10<T>& ud,
                      LaneOutputs<T>& out) {
  if (!all(free)) {
    T W[6];
    for (int j = 0; j < 6; ++j) {
      T s = Q(j) - h(j);
      for (int i = 0; i < 2; ++i) s -= M.C[i][0][j] * ud(6 + 2 * i) + M.C[i][1][j] * ud(7 + 2 * i);
      W[j] = s;
    }
    for (int j = 0; j < 3; ++j) {
      out.lc_force[j] = select(free, T(0.0), W[j]);
      out.lc_torque[j] = select(free, T(0.0), W[3 + j]);
    }
  } else {
    for (int j = 0; j < 3; ++j) { out.lc_force[j] = T(0.0); out.lc_torque[j] = T(0.0); }
  }
}

// Kinematic rates: position and attitude from the body speeds (free flight), wing angles and their
// accelerations (not in prescribed mode, where the engine imposes them after each substep).
template <class T>
void kinematic_rates(const T* x, const Kin<T>& k, const V10<T>& ud, Msk<T> free, Msk<T> presc, T* dx) {
  const T* q = x + sx::kQuat;
  const V3<T> Xd = k.Rq * k.v;
  const T wx = k.om.x(), wy = k.om.y(), wz = k.om.z();
  T r[sx::kTheta];
  for (int j = 0; j < 3; ++j) r[sx::kPos + j] = Xd(j);
  r[sx::kQuat + 0] = 0.5 * (-q[1] * wx - q[2] * wy - q[3] * wz);
  r[sx::kQuat + 1] = 0.5 * (q[0] * wx + q[2] * wz - q[3] * wy);
  r[sx::kQuat + 2] = 0.5 * (q[0] * wy - q[1] * wz + q[3] * wx);
  r[sx::kQuat + 3] = 0.5 * (q[0] * wz + q[1] * wy - q[2] * wx);
  for (int j = 0; j < 3; ++j) { r[sx::kVel + j] = ud(j); r[sx::kOmega + j] = ud(3 + j); }
  for (int j = 0; j < sx::kTheta; ++j) dx[j] = select(free, r[j], T(0.0));
  for (int i = 0; i < 2; ++i) {
    dx[sx::kTheta + i] = select(presc, T(0.0), k.thd[i]);
    dx[sx::kPhi + i] = select(presc, T(0.0), k.phd[i]);
    dx[sx::kThetaDot + i] = select(presc, T(0.0), ud(6 + 2 * i));
    dx[sx::kPhiDot + i] = select(presc, T(0.0), ud(7 + 2 * i));
  }
}

}  // namespace

// One evaluation of the equations of motion: kinematics, then each force group in turn into the
// generalized forces Q (docs/model.md, one section per group), then M u' = Q + G - h.
template <class T>
void derivative_lanes(const LaneParams<T>& p, const LaneDrive<T>& d, T t, const T* x, const T wake_t_rev[2], T* dx,
                      LaneOutputs<T>& out, const StopperRegime<T>* rg) {
  const Msk<T> free = p.mode == T((double)static_cast<int>(Mode::Free));
  const Msk<T> presc = p.mode == T((double)static_cast<int>(Mode::Prescribed));
  Kin<T> k;
  T thdd_p[2], phdd_p[2];
  fill_kinematics(p, d, t, x, k, thdd_p, phdd_p);

  // rigid bodies: mass matrix, velocity terms, gravity (Kane's equations, eq. 2.1-2.3, 6.2)
  MassMatrix<T> M;
  V10<T> h, G;
  assemble_rigid(p, k, M, h, G);
  V10<T> Q = V10<T>::Zero();
  const auto& ef = p.effects;
  out.p_aero = T(0.0);
  out.contact = Msk<T>(false);
  out.contact_speed = T(0.0);
  out.stopper = Msk<T>(false);

  // blade elements and added mass of each wing (eq. 2.8-2.11)
  V3<T> wingF[2] = {V3<T>::Zero(), V3<T>::Zero()};
  AddedMass<T> am[2];
  {
    BladeElementInputs<T> in;
    const Msk<T> twist = effect_on(p, effect::twist_lift_factor);
    in.Lf = select(twist, ef.p0[effect::twist_lift_factor], T(1.0));
    in.Df = select(twist, ef.p1[effect::twist_lift_factor], T(1.0));
    for (int i = 0; i < 2; ++i) {
      in.wing = is_on(p.aero_on) && p.wing_model[i] != T((double)static_cast<int>(WingModel::ProofMass));
      if (!any(in.wing)) continue;
      const WingRates<T>& wr = k.wr[i];
      in.wake = wake_capture_gain(p, d, t, wake_t_rev[i], i, presc);
      blade_element_forces(p, k, i, wr, in, Q, wingF[i], out.p_aero);
      added_mass(k, i, wr, p.strip_moments[i], M, h, am[i]);
    }
  }
  stroke_plane_heave(p, x, k, wingF, Q, dx);  // effect stroke_plane_compliance (sec. 2.4)
  damper_forces(p, k, Q);                     // sec. 5.4
  if (any(free)) ground_forces(p, x, k, free, Q, out.contact, out.contact_speed);

  // actuators and drivers (eq. 2.4, 6.1), springs, flexures and stoppers (sec. 2.4, 5.2, 5.3),
  // thermal nodes (eq. 3.3-3.5)
  const T eta = gearbox_efficiency(p);
  for (int i = 0; i < 2; ++i) {
    const Motor<T> mo = actuator_and_driver(p, d, x, i, k.thd[i], eta, out, dx);
    Q(6 + 2 * i) += mo.tau_m + spring_torque(p, k.th[i]);
    const Msk<T> plate = p.wing_model[i] != T((double)static_cast<int>(WingModel::ProofMass));
    Msk<T> stop(false);
    const T tp = flexure_and_stopper_torque(p, k.ph[i], k.phd[i], stop, rg ? &rg->hold : nullptr,
                                            rg ? &rg->contact[i] : nullptr);
    Q(7 + 2 * i) = select(plate, Q(7 + 2 * i) + tp, Q(7 + 2 * i));
    out.stopper = out.stopper || (stop && plate);
    motor_thermal_rates(p, x, i, mo.I, k.thd[i], dx);
  }

  const V10<T> ud = solve_accelerations(p, free, presc, M, V10<T>(Q + G - h), thdd_p, phdd_p);
  load_cell_wrench(free, M, h, Q, ud, out);
  // aerodynamic force per wing including the added-mass force -sum m_j a_n,j n (eq. 2.11)
  for (int i = 0; i < 2; ++i)
    if (am[i].on) {
      const T ul[8] = {ud(0), ud(1), ud(2), ud(3), ud(4), ud(5), ud(6 + 2 * i), ud(7 + 2 * i)};
      wingF[i] -= am[i].W1.dot(am[i].Bt(ul) + am[i].E) * k.w[i].n;
    }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) out.wing_force[3 * i + j] = wingF[i](j);
  kinematic_rates(x, k, ud, free, presc, dx);
}

template <class T>
T mechanical_energy_lanes(const LaneParams<T>& p, const T* x) {
  LaneDrive<T> d;
  d.set_lane(0, Drive{});
  for (int l = 1; l < T::width; ++l) d.set_lane(l, Drive{});
  Kin<T> k;
  T a[2], b[2];
  fill_kinematics(p, d, T(0.0), x, k, a, b);
  MassMatrix<T> M;
  V10<T> h, G;
  assemble_rigid(p, k, M, h, G);
  T E = 0.5 * mass_quadratic_form(M, k.u);
  for (int i = 0; i < 2; ++i) {
    E += spring_energy(p, k.th[i]);
    const Msk<T> plate = p.wing_model[i] != T((double)static_cast<int>(WingModel::ProofMass));
    const T ex = abs(k.ph[i]) - p.phi_stop;
    T Ew = 0.5 * p.K_w * k.ph[i] * k.ph[i];
    Ew = select(is_on(p.stoppers_on) && ex > T(0.0), Ew + 0.5 * p.k_stop * ex * ex, Ew);
    E = select(plate, E + Ew, E);
  }
  const V3<T> X(x[sx::kPos], x[sx::kPos + 1], x[sx::kPos + 2]);
  auto pe = [&](T m, const V3<T>& pb) { return T(m * p.g * (X + k.Rq * pb).z()); };
  T Eg = pe(p.body_mass, V3<T>(p.body_com[0], p.body_com[1], p.body_com[2]));
  for (int i = 0; i < 2; ++i) {
    const Msk<T> plate = p.wing_model[i] != T((double)static_cast<int>(WingModel::ProofMass));
    Eg = select(plate, Eg + pe(p.wing_mass, V3<T>(k.w[i].h + k.w[i].R * V3<T>(p.wing_com[0], p.wing_com[1], p.wing_com[2]))), Eg);
  }
  return select(is_on(p.gravity_on), E + Eg, E);
}

template <class T>
void stopper_contact_lanes(const LaneParams<T>& p, const T* x, Msk<T> contact[2], T ex[2], T push[2]) {
  for (int i = 0; i < 2; ++i) {
    const Msk<T> plate = p.wing_model[i] != T((double)static_cast<int>(WingModel::ProofMass));
    push[i] = stopper_push(p, x[sx::kPhi + i], x[sx::kPhiDot + i], ex[i]);
    contact[i] = plate && is_on(p.stoppers_on) && ex[i] > T(0.0) && push[i] > T(0.0);
  }
}

template <class T>
T stopper_damping_lanes(const LaneParams<T>& p) { return stopper_damping(p); }

// The strips' added-mass moment matrix of each wing, sum_j m_a,j e_j e_j^T with e_j = (1, r_j,
// z_j) (eq. 2.11; docs/model.md, "Added mass"), over the lanes where the wing has aerodynamics.
template <class T>
void prepare_lanes(LaneParams<T>& p) {
  p.stop_c = stopper_damping_of(p);
  rigid_constant_part(p, p.rigid_const);
  for (int j = 0; j < p.max_strips; ++j) {  // the blade-element loop's constant factors (eq. 2.8-2.10)
    const T cj = p.strip_chord[j], dr = p.strip_dr[j];
    p.strip_q[j] = 0.5 * p.rho * cj * dr;
    p.strip_rot[j] = kPi * (0.75 - p.x0_hat) * p.rho * cj * cj * dr;  // rotational_coefficient (aero.hpp)
    p.strip_zc[j] = (p.cop_hat - p.x0_hat) * cj;
    p.strip_zm[j] = (0.5 - p.x0_hat) * cj;
  }
  for (int i = 0; i < 2; ++i) {
    const Msk<T> wing = is_on(p.aero_on) && p.wing_model[i] != T((double)static_cast<int>(WingModel::ProofMass));
    T (&Wm)[3][3] = p.strip_moments[i];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) Wm[a][b] = T(0.0);
    for (int j = 0; j < p.max_strips; ++j) {
      const Msk<T> strip = wing && T((double)j) < p.n_strips;
      const T r = p.strip_r[j], cj = p.strip_chord[j], dr = p.strip_dr[j];
      const T ma = p.rho * kPi * cj * cj * dr / 4.0;
      const T e[3] = {T(1.0), r, p.strip_zm[j]};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) Wm[a][b] = select(strip, Wm[a][b] + ma * e[a] * e[b], Wm[a][b]);
    }
  }
}

// ---- instantiations: one lane and kLanes lanes
#define FWMAV_INSTANTIATE(T)                                                                                 \
  template void prepare_lanes<T>(LaneParams<T>&);                                                            \
  template void derivative_lanes<T>(const LaneParams<T>&, const LaneDrive<T>&, T, const T*, const T[2], T*,  \
                                    LaneOutputs<T>&, const StopperRegime<T>*);                               \
  template T stopper_damping_lanes<T>(const LaneParams<T>&);                                                 \
  template void stopper_contact_lanes<T>(const LaneParams<T>&, const T*, typename T::Mask[2], T[2], T[2]);    \
  template T mechanical_energy_lanes<T>(const LaneParams<T>&, const T*);                                     \
  template T motor_current_lanes<T>(const LaneParams<T>&, const T*, int, T);                                 \
  template T commanded_voltage_lanes<T>(const LaneParams<T>&, const LaneDrive<T>&, const T*, int);           \
  template void prescribed_kinematics_lanes<T>(const LaneParams<T>&, T, T[3], T[3]);                         \
  template T current_loop_update_lanes<T>(T, T, T, T, T, T, T, T&, T&);
FWMAV_INSTANTIATE(Pack<1>)
#if 1
FWMAV_INSTANTIATE(Pack<kLanes>)
#endif
#undef FWMAV_INSTANTIATE

// ---- the scalar API (dynamics.hpp): the same code at one lane
using P1 = Pack<1>;
namespace {
LaneParams<P1> one_lane(const VehicleParams& p) {
  LaneParams<P1> lp;
  lp.set_lane(0, p);
  prepare_lanes(lp);
  return lp;
}
void load(const double* x, P1* X) {
  for (int j = 0; j < sx::kN; ++j) X[j] = P1(x[j]);
}
}  // namespace

double commanded_voltage(const VehicleParams& p, const Drive& d, const double* x, int m) {
  LaneDrive<P1> ld;
  ld.set_lane(0, d);
  P1 X[sx::kN];
  load(x, X);
  return commanded_voltage_lanes(one_lane(p), ld, X, m)[0];
}

double motor_current(const VehicleParams& p, const double* x, int m, double v) {
  P1 X[sx::kN];
  load(x, X);
  return motor_current_lanes(one_lane(p), X, m, P1(v))[0];
}

double current_loop_update(double v_cmd, double r_nominal, double i_meas, double kp, double ki,
                           double v_supply, double dt, double& integral, double& i_ref) {
  P1 in(integral), ir(i_ref);
  const P1 v = current_loop_update_lanes(P1(v_cmd), P1(r_nominal), P1(i_meas), P1(kp), P1(ki), P1(v_supply), P1(dt), in, ir);
  integral = in[0];
  i_ref = ir[0];
  return v[0];
}

void prescribed_kinematics(const VehicleParams& p, double t, double th[3], double ph[3]) {
  P1 a[3], b[3];
  prescribed_kinematics_lanes(one_lane(p), P1(t), a, b);
  for (int j = 0; j < 3; ++j) { th[j] = a[j][0]; ph[j] = b[j][0]; }
}

void derivative(const VehicleParams& p, const Drive& d, double t, const double* x,
                const double wake_t_rev[2], double* dx, Outputs& out) {
  LaneDrive<P1> ld;
  ld.set_lane(0, d);
  P1 X[sx::kN], DX[sx::kN];
  load(x, X);
  const P1 tr[2] = {P1(wake_t_rev[0]), P1(wake_t_rev[1])};
  LaneOutputs<P1> lo;
  derivative_lanes(one_lane(p), ld, P1(t), X, tr, DX, lo);
  for (int j = 0; j < sx::kN; ++j) dx[j] = DX[j][0];
  lo.get_lane(0, out);
}

double mechanical_energy(const VehicleParams& p, const double* x) {
  P1 X[sx::kN];
  load(x, X);
  return mechanical_energy_lanes(one_lane(p), X)[0];
}

}  // namespace fwmav
