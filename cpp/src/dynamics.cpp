// Equations of motion of one vehicle (see docs/model.md for the derivation).
#include "fwmav/dynamics.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "fwmav/aero.hpp"
#include "fwmav/thermal.hpp"

namespace fwmav {
namespace {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;
using M10 = Eigen::Matrix<double, 10, 10>;
using V10 = Eigen::Matrix<double, 10, 1>;
using J310 = Eigen::Matrix<double, 3, 10>;

// Geometry of wing i (0 = left, sigma = +1; 1 = right, sigma = -1) in the body frame.
struct WingFrame {
  double sigma;
  V3 h;  // shaft point
  V3 a;  // flap axis (positive theta moves the wing forward)
  V3 s;  // outward span direction
  V3 b;  // pitch axis (= sigma * s)
  V3 t;  // forward stroke direction (= a x s)
  V3 c;  // chord direction, leading edge -> trailing edge
  V3 n;  // plate normal (= b x c)
  M3 R;  // columns s, c, n: wing coordinates -> body
};

WingFrame wing_frame(const VehicleParams& p, int i, double th, double ph) {
  WingFrame w;
  w.sigma = (i == 0) ? 1.0 : -1.0;
  w.h = V3(p.hinge[0], w.sigma * p.hinge[1], p.hinge[2]);
  const double ct = std::cos(th), st = std::sin(th), cp = std::cos(ph), sp = std::sin(ph);
  w.a = V3(0, 0, -w.sigma);
  w.s = V3(st, w.sigma * ct, 0);
  w.b = w.sigma * w.s;
  w.t = V3(ct, -w.sigma * st, 0);
  w.c = V3(-sp * ct, w.sigma * sp * st, -cp);
  w.n = V3(-cp * ct, w.sigma * cp * st, sp);
  w.R.col(0) = w.s;
  w.R.col(1) = w.c;
  w.R.col(2) = w.n;
  return w;
}

M3 sym3(const std::array<double, 6>& I) {
  M3 m;
  m << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
  return m;
}

M3 quat_to_R(const double* q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  M3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// Partial velocities of a point of wing i at body position pt (relative position d from the hinge).
J310 point_jacobian(const WingFrame& w, int i, const V3& pt, bool wing_point) {
  J310 J = J310::Zero();
  J.block<3, 3>(0, 0).setIdentity();
  // omega x pt = -[pt]x omega
  J(0, 4) = pt.z();  J(0, 5) = -pt.y();
  J(1, 3) = -pt.z(); J(1, 5) = pt.x();
  J(2, 3) = pt.y();  J(2, 4) = -pt.x();
  if (wing_point) {
    const V3 d = pt - w.h;
    J.col(6 + 2 * i) = w.a.cross(d);
    J.col(7 + 2 * i) = w.b.cross(d);
  }
  return J;
}

struct Kin {
  WingFrame w[2];
  double th[2], ph[2], thd[2], phd[2];
  V3 v, om, gB, windB;
  M3 Rq;
  V10 u;
};

// Gearbox efficiency, lowered by the gearbox_wear effect.
double gearbox_efficiency(const VehicleParams& p) {
  return p.gear_eff * (p.effects.on[kGearboxWear] ? 1.0 - p.effects.p0[kGearboxWear] : 1.0);
}

// Rigid-body mass matrix M, velocity terms h and gravity forces G (generalized, 10 DOF).
// Generalized inertia of rigid parts, written block by block over the local speeds
// [v(3), omega(3), thetadot_i, phidot_i] of one wing (the body uses the first six only).
using M8 = Eigen::Matrix<double, 8, 8>;
using V8 = Eigen::Matrix<double, 8, 1>;

// Point mass m at body position pc with flap/pitch partials c1, c2 of its velocity; a0 its
// acceleration at u' = 0; f an applied force (gravity) at the point.
inline void add_point_mass(M8& M, V8& h, V8& G, double m, const V3& pc, const V3& c1, const V3& c2,
                           const V3& a0, const V3& f) {
  const double pp = pc.squaredNorm();
  M.block<3, 3>(0, 0).diagonal().array() += m;
  M3 px;
  px << 0, -pc.z(), pc.y(), pc.z(), 0, -pc.x(), -pc.y(), pc.x(), 0;
  M.block<3, 3>(0, 3) -= m * px;
  M.block<3, 3>(3, 0) += m * px;
  M.block<3, 3>(3, 3) += m * (pp * M3::Identity() - pc * pc.transpose());
  const V3 pc1 = pc.cross(c1), pc2 = pc.cross(c2);
  M.block<3, 1>(0, 6) += m * c1; M.block<1, 3>(6, 0) += m * c1.transpose();
  M.block<3, 1>(0, 7) += m * c2; M.block<1, 3>(7, 0) += m * c2.transpose();
  M.block<3, 1>(3, 6) += m * pc1; M.block<1, 3>(6, 3) += m * pc1.transpose();
  M.block<3, 1>(3, 7) += m * pc2; M.block<1, 3>(7, 3) += m * pc2.transpose();
  M(6, 6) += m * c1.dot(c1);
  M(6, 7) += m * c1.dot(c2); M(7, 6) += m * c1.dot(c2);
  M(7, 7) += m * c2.dot(c2);
  const V3 ma0 = m * a0;
  h.segment<3>(0) += ma0; h.segment<3>(3) += pc.cross(ma0); h(6) += c1.dot(ma0); h(7) += c2.dot(ma0);
  G.segment<3>(0) += f; G.segment<3>(3) += pc.cross(f); G(6) += c1.dot(f); G(7) += c2.dot(f);
}

// Rotational inertia I (about the part's CoM, body axes) with angular partials [I3, a, b]; tau0 =
// I alpha0 + omega_part x I omega_part.
inline void add_rotational_inertia(M8& M, V8& h, const M3& I, const V3& a, const V3& b, const V3& tau0) {
  const V3 Ia = I * a, Ib = I * b;
  M.block<3, 3>(3, 3) += I;
  M.block<3, 1>(3, 6) += Ia; M.block<1, 3>(6, 3) += Ia.transpose();
  M.block<3, 1>(3, 7) += Ib; M.block<1, 3>(7, 3) += Ib.transpose();
  M(6, 6) += a.dot(Ia);
  M(6, 7) += a.dot(Ib); M(7, 6) += a.dot(Ib);
  M(7, 7) += b.dot(Ib);
  h.segment<3>(3) += tau0; h(6) += a.dot(tau0); h(7) += b.dot(tau0);
}

// Adds a wing's local 8x8 block to the 10-DOF system (rows 0..5 and 6+2i, 7+2i).
inline void scatter8(M10& M, V10& h, V10& G, const M8& m8, const V8& h8, const V8& g8, int i) {
  const int idx[8] = {0, 1, 2, 3, 4, 5, 6 + 2 * i, 7 + 2 * i};
  for (int r = 0; r < 8; ++r) {
    h(idx[r]) += h8(r);
    G(idx[r]) += g8(r);
    for (int c = 0; c < 8; ++c) M(idx[r], idx[c]) += m8(r, c);
  }
}

// Rigid-body mass matrix M, velocity terms h and gravity forces G (generalized, 10 DOF).
void assemble_rigid(const VehicleParams& p, const Kin& k, M10& M, V10& h, V10& G) {
  M.setZero();
  h.setZero();
  G.setZero();
  const V3& v = k.v;
  const V3& om = k.om;
  const V3 zero = V3::Zero();
  // core body (with dampers folded in by the Python layer)
  {
    M8 m8 = M8::Zero();
    V8 h8 = V8::Zero(), g8 = V8::Zero();
    const V3 pb(p.body_com[0], p.body_com[1], p.body_com[2]);
    const M3 I = sym3(p.body_inertia);
    add_point_mass(m8, h8, g8, p.body_mass, pb, zero, zero, om.cross(v) + om.cross(om.cross(pb)), p.body_mass * k.gB);
    add_rotational_inertia(m8, h8, I, zero, zero, om.cross(I * om));
    M.block<6, 6>(0, 0) += m8.block<6, 6>(0, 0);
    h.segment<6>(0) += h8.segment<6>(0);
    G.segment<6>(0) += g8.segment<6>(0);
  }
  for (int i = 0; i < 2; ++i) {
    const WingFrame& w = k.w[i];
    const V3 Om = k.thd[i] * w.a + k.phd[i] * w.b;
    const V3 Omd0 = k.phd[i] * k.thd[i] * w.a.cross(w.b);
    const bool proof = p.wing_model[i] == static_cast<int>(WingModel::ProofMass);
    M8 m8 = M8::Zero();
    V8 h8 = V8::Zero(), g8 = V8::Zero();
    // hub: flap-only inertia about the shaft axis (plus the proof mass in that mode)
    const double Jh = p.hub_inertia + (proof ? p.proof_mass_inertia : 0.0);
    if (Jh > 0) {
      const M3 I = Jh * w.a * w.a.transpose();
      const V3 omh = om + k.thd[i] * w.a;
      add_rotational_inertia(m8, h8, I, w.a, zero, I * om.cross(k.thd[i] * w.a) + omh.cross(I * omh));
    }
    // reflected rotor inertia (eq. 2.4), through the same (possibly worn) gearbox as the torque
    m8(6, 6) += gearbox_efficiency(p) * p.gear_ratio * p.gear_ratio * p.J_m;
    if (!proof && p.wing_mass > 0) {
      // wing plate
      const V3 d = w.R * V3(p.wing_com[0], p.wing_com[1], p.wing_com[2]);
      const V3 pc = w.h + d;
      const M3 I = w.R * sym3(p.wing_inertia) * w.R.transpose();
      const V3 omw = om + Om;
      const V3 a0 = om.cross(v) + om.cross(om.cross(pc)) + 2.0 * om.cross(Om.cross(d)) +
                    Omd0.cross(d) + Om.cross(Om.cross(d));
      const V3 al0 = Omd0 + om.cross(Om);
      add_point_mass(m8, h8, g8, p.wing_mass, pc, w.a.cross(d), w.b.cross(d), a0, p.wing_mass * k.gB);
      add_rotational_inertia(m8, h8, I, w.a, w.b, I * al0 + omw.cross(I * omw));
    }
    scatter8(M, h, G, m8, h8, g8, i);
  }
}

double spring_torque(const VehicleParams& p, double th) {
  double K = p.K_s;
  const Effects& e = p.effects;
  if (e.on[kSpringAsymmetry]) K *= (th >= 0 ? 1.0 + 0.5 * e.p0[kSpringAsymmetry] : 1.0 - 0.5 * e.p0[kSpringAsymmetry]);
  double tau = -K * th;
  if (e.on[kSpringLimitStiffening]) {
    const double lim = e.p0[kSpringLimitStiffening];
    const double ex = std::abs(th) - lim;
    if (ex > 0) tau -= e.p1[kSpringLimitStiffening] * p.K_s * ex * (th > 0 ? 1.0 : -1.0);
  }
  return tau;
}

double spring_energy(const VehicleParams& p, double th) {
  double K = p.K_s;
  const Effects& e = p.effects;
  if (e.on[kSpringAsymmetry]) K *= (th >= 0 ? 1.0 + 0.5 * e.p0[kSpringAsymmetry] : 1.0 - 0.5 * e.p0[kSpringAsymmetry]);
  double E = 0.5 * K * th * th;
  if (e.on[kSpringLimitStiffening]) {
    const double ex = std::abs(th) - e.p0[kSpringLimitStiffening];
    if (ex > 0) E += 0.5 * e.p1[kSpringLimitStiffening] * p.K_s * ex * ex;
  }
  return E;
}

double restitution_damping_ratio(double e) {
  e = std::clamp(e, 1e-6, 1.0);
  const double l = std::log(e);
  return -l / std::sqrt(kPi * kPi + l * l);
}

// Stopper torque on the pitch DOF (penalty contact, pushes only).
double stopper_torque(const VehicleParams& p, double ph, double phd, int& contact) {
  if (!p.stoppers_on) return 0.0;
  const double ex = std::abs(ph) - p.phi_stop;
  if (ex <= 0) return 0.0;
  contact = 1;
  const double e = p.effects.on[kStopperRebound] ? p.effects.p0[kStopperRebound] : p.e_stop;
  const double c = 2.0 * restitution_damping_ratio(e) * std::sqrt(p.k_stop * std::max(p.pitch_inertia, 1e-30));
  const double sg = ph > 0 ? 1.0 : -1.0;
  const double push = p.k_stop * ex + c * sg * phd;  // along -sign(phi)
  return -sg * std::max(push, 0.0);
}

void fill_kinematics(const VehicleParams& p, const Drive& d, double t, const double* x, Kin& k,
                     double thdd_presc[2], double phdd_presc[2]) {
  const bool presc = p.mode == static_cast<int>(Mode::Prescribed);
  const bool clamped = p.mode != static_cast<int>(Mode::Free);
  for (int i = 0; i < 2; ++i) {
    if (presc) {
      double th[3], ph[3];
      prescribed_kinematics(p, t, th, ph);
      k.th[i] = th[0]; k.thd[i] = th[1]; thdd_presc[i] = th[2];
      k.ph[i] = ph[0]; k.phd[i] = ph[1]; phdd_presc[i] = ph[2];
    } else {
      k.th[i] = x[sx::kTheta + i];
      k.thd[i] = x[sx::kThetaDot + i];
      k.ph[i] = x[sx::kPhi + i];
      k.phd[i] = x[sx::kPhiDot + i];
      if (p.wing_model[i] == static_cast<int>(WingModel::ProofMass)) { k.ph[i] = 0; k.phd[i] = 0; }
    }
    k.w[i] = wing_frame(p, i, k.th[i], k.ph[i]);
  }
  if (clamped) {
    k.v.setZero();
    k.om.setZero();
  } else {
    k.v = V3(x[sx::kVel], x[sx::kVel + 1], x[sx::kVel + 2]);
    k.om = V3(x[sx::kOmega], x[sx::kOmega + 1], x[sx::kOmega + 2]);
  }
  k.Rq = quat_to_R(x + sx::kQuat);
  k.gB = p.gravity_on ? V3(k.Rq.transpose() * V3(0, 0, -p.g)) : V3::Zero();
  k.windB = k.Rq.transpose() * V3(d.wind[0], d.wind[1], d.wind[2]);
  k.u << k.v, k.om, k.thd[0], k.phd[0], k.thd[1], k.phd[1];
}

}  // namespace

double commanded_voltage(const VehicleParams& p, const Drive& d, const double* x, int m) {
  const double uin = 0.5 * d.vpp[m] * std::sin(x[sx::kDrivePhase + m] + d.phase[m]) + d.vb[m];
  return std::clamp((uin - 2.5) / 2.5, -1.0, 1.0) * p.V_supply;  // motor driver (sec. 4.6.5)
}

double motor_current(const VehicleParams& p, const double* x, int m, double v) {
  if (!p.motor_connected) return 0.0;
  const double V = std::clamp(v, -p.V_supply, p.V_supply);
  return (V - p.k_a[m] * p.gear_ratio * x[sx::kThetaDot + m]) / winding_resistance(p, x[sx::kTw + m]);
}

double current_loop_update(double v_cmd, double r_nominal, double i_meas, double kp, double ki,
                           double v_supply, double dt, double& integral, double& i_ref) {
  i_ref = v_cmd / r_nominal;  // Ohm's law with the nominal resistance (sec. 6.2)
  const double e = i_ref - i_meas;
  const double trial = integral + e * dt;
  const double v_trial = v_cmd + kp * e + ki * trial;
  // anti-windup by conditional integration: no integration while the output would saturate in the
  // direction the error pushes it
  if ((v_trial > v_supply && e > 0) || (v_trial < -v_supply && e < 0))
    return std::clamp(v_cmd + kp * e + ki * integral, -v_supply, v_supply);
  integral = trial;
  return std::clamp(v_trial, -v_supply, v_supply);
}

void prescribed_kinematics(const VehicleParams& p, double t, double th[3], double ph[3]) {
  const double w = 2.0 * kPi * p.pk_freq;
  const double s = std::sin(w * t), c = std::cos(w * t);
  th[0] = p.pk_theta_mean + p.pk_theta_amp * s;
  th[1] = p.pk_theta_amp * w * c;
  th[2] = -p.pk_theta_amp * w * w * s;
  // phi = A tanh(kappa cos(wt)) / tanh(kappa): pitched back (phi > 0) on the forward stroke.
  const double kap = p.pk_phi_sharpness;
  const double A = p.pk_phi_amp / std::tanh(kap);
  const double T = std::tanh(kap * c);
  const double sech2 = 1.0 - T * T;
  const double cd = -w * s, cdd = -w * w * c;  // derivatives of cos(wt)
  ph[0] = A * T;
  ph[1] = A * sech2 * kap * cd;
  ph[2] = A * kap * (sech2 * cdd - 2.0 * T * sech2 * kap * cd * cd);
}

void derivative(const VehicleParams& p, const Drive& d, double t, const double* x,
                const double wake_t_rev[2], double* dx, Outputs& out) {
  const bool free = p.mode == static_cast<int>(Mode::Free);
  const bool presc = p.mode == static_cast<int>(Mode::Prescribed);
  Kin k;
  double thdd_p[2] = {0, 0}, phdd_p[2] = {0, 0};
  fill_kinematics(p, d, t, x, k, thdd_p, phdd_p);

  M10 M;
  V10 h, G;
  assemble_rigid(p, k, M, h, G);
  V10 Q = V10::Zero();
  const Effects& ef = p.effects;
  out.p_aero = 0.0;
  out.contact = 0;
  out.contact_speed = 0.0;
  out.stopper = 0;
  for (int j = 0; j < 6; ++j) out.wing_force[j] = 0.0;

  // ---- aerodynamics of the wings: blade elements over spanwise strips (eq. 2.8-2.11).
  // Strip forces enter the generalized forces through the total force and the moment about the
  // hinge; the added mass (eq. 2.11) is affine in the strip position, so it enters the mass matrix
  // through a 3x3 moment matrix of the strips (docs/model.md, "Added mass").
  V3 wingF[2] = {V3::Zero(), V3::Zero()};
  Eigen::Matrix<double, 8, 3> addB[2];  // over the wing's local speeds [v, omega, thetadot_i, phidot_i]
  Eigen::Vector3d addE[2], addW1[2];
  bool add_on[2] = {false, false};
  if (p.aero_on) {
    const double Crot = rotational_coefficient(p.x0_hat);
    const bool twist = ef.on[kTwistLiftFactor];  // see "twist_lift_factor" below
    for (int i = 0; i < 2; ++i) {
      if (p.wing_model[i] == static_cast<int>(WingModel::ProofMass)) continue;
      const WingFrame& w = k.w[i];
      const V3 Om = k.thd[i] * w.a + k.phd[i] * w.b;
      const V3 Omd0 = k.phd[i] * k.thd[i] * w.a.cross(w.b);
      const V3 omw = k.om + Om;
      double wake = 1.0;
      if (ef.on[kWakeCapture]) {
        const double f = presc ? p.pk_freq : std::max(d.freq[i], 1e-3);
        const double tau = std::max(ef.p1[kWakeCapture] / f, 1e-6);
        wake += ef.p0[kWakeCapture] * std::exp(-std::max(t - wake_t_rev[i], 0.0) / tau);
      }
      // air-relative velocity of the axis point at span r: v0 + r v1
      const V3 v0 = k.v + k.om.cross(w.h) - k.windB;
      const V3 v1 = k.om.cross(w.s) + k.thd[i] * w.a.cross(w.s);
      const V3 wc = omw.cross(w.c);  // velocity per unit chordwise offset
      const double prate = k.phd[i] + w.b.dot(k.om);  // pitch rate of the plate relative to the air
      V3 Ftot = V3::Zero(), Mh = V3::Zero();
      double Wm[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
      for (int j = 0; j < p.n_strips; ++j) {
        const double r = p.strip_r[j], cj = p.strip_chord[j], dr = p.strip_dr[j];
        const V3 vrel = v0 + r * v1;
        const V3 vt = vrel - vrel.dot(w.s) * w.s;  // without the spanwise part
        const double Ut = vt.norm();
        const double zc = (p.cop_hat - p.x0_hat) * cj;
        const double zm = (0.5 - p.x0_hat) * cj;
        if (Ut > 1e-12) {
          const double vn = w.n.dot(vt), vc = w.c.dot(vt);
          const double alpha = std::atan2(std::abs(vn), std::abs(vc));
          double CL, CD;
          lift_drag_coefficients(alpha, CL, CD);
          const double U = Ut + prate * zm * vn / Ut;  // eq. 2.9
          const double Ftr = 0.5 * p.rho * U * U * cj * dr * std::sqrt(CL * CL + CD * CD) * wake;
          const double Fn = -(vn >= 0 ? 1.0 : -1.0) * Ftr - Crot * p.rho * Ut * prate * cj * cj * dr;  // eq. 2.8, 2.10
          V3 F = Fn * w.n;
          // ---- twist_lift_factor (Table 4.6's L_correct, D_correct; issue 13) -- BEGIN
          // The translational force Ft (along n) is split into its drag part, along the strip's
          // air-relative velocity vt, and its lift part (the rest, perpendicular to vt); they are
          // scaled by the lift factor p0 and the drag factor p1. The rotational force (eq. 2.10)
          // and the added mass are unchanged; the hinge torque and p_aero below use the new F.
          if (twist) {
            const V3 Ft = (-(vn >= 0 ? 1.0 : -1.0) * Ftr) * w.n;
            const V3 uhat = vt / Ut;
            const V3 Fd = Ft.dot(uhat) * uhat;
            const double Frot = -Crot * p.rho * Ut * prate * cj * cj * dr;  // eq. 2.10, as in Fn
            F = Frot * w.n + ef.p0[kTwistLiftFactor] * (Ft - Fd) + ef.p1[kTwistLiftFactor] * Fd;
          }
          // ---- twist_lift_factor -- END
          const V3 dcp = r * w.s + zc * w.c;
          Ftot += F;
          Mh += dcp.cross(F);
          out.p_aero -= F.dot(vrel + zc * wc);
        }
        const double ma = p.rho * kPi * cj * cj * dr / 4.0;
        const double e[3] = {1.0, r, zm};
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Wm[a][b] += ma * e[a] * e[b];
      }
      Q.segment<3>(0) += Ftot;
      Q.segment<3>(3) += w.h.cross(Ftot) + Mh;
      Q(6 + 2 * i) += w.a.dot(Mh);
      Q(7 + 2 * i) += w.b.dot(Mh);
      wingF[i] = Ftot;
      // added mass: row R_j = A0 + r_j A1 + z_j A2 of the normal velocity at the mid-chord point
      Eigen::Matrix<double, 8, 3> B = Eigen::Matrix<double, 8, 3>::Zero();
      B.block<3, 1>(0, 0) = w.n;
      B.block<3, 1>(3, 0) = w.h.cross(w.n);
      B.block<3, 1>(3, 1) = -w.sigma * w.c;
      B(6, 1) = w.n.dot(w.t);
      B.block<3, 1>(3, 2) = w.b;
      B(6, 2) = w.n.dot(w.a.cross(w.c));
      B(7, 2) = 1.0;
      // velocity part of the normal acceleration, affine in the point offset d: e0 + r e1 + z e2
      auto an0 = [&](const V3& dd) {
        const V3 pp = w.h + dd;
        const V3 am0 = k.om.cross(k.v) + k.om.cross(k.om.cross(pp)) + 2.0 * k.om.cross(Om.cross(dd)) +
                       Omd0.cross(dd) + Om.cross(Om.cross(dd));
        const V3 vm = k.v + k.om.cross(pp) + Om.cross(dd) - k.windB;
        return w.n.dot(am0) + omw.cross(w.n).dot(vm);
      };
      const double e0 = an0(V3::Zero());
      const Eigen::Vector3d E(e0, an0(w.s) - e0, an0(w.c) - e0);
      Eigen::Matrix3d W;
      W << Wm[0][0], Wm[0][1], Wm[0][2], Wm[1][0], Wm[1][1], Wm[1][2], Wm[2][0], Wm[2][1], Wm[2][2];
      const Eigen::Matrix<double, 8, 3> BW = B * W;
      const M8 m8 = BW * B.transpose();
      const V8 h8 = BW * E;
      const int idx[8] = {0, 1, 2, 3, 4, 5, 6 + 2 * i, 7 + 2 * i};
      for (int r = 0; r < 8; ++r) {
        h(idx[r]) += h8(r);
        for (int c = 0; c < 8; ++c) M(idx[r], idx[c]) += m8(r, c);
      }
      addB[i] = B;
      addE[i] = E;
      addW1[i] = W.col(0);  // sum of m_j e_j
      add_on[i] = true;
    }
  }

  // ---- stroke-plane compliance: vertical heave of each wing driven by its lift (sec. 2.4)
  const bool heave_on = ef.on[kStrokePlaneCompliance] && p.wing_mass > 0;
  double heave_acc[2] = {0, 0};
  if (heave_on) {
    const double wn = 2.0 * kPi * ef.p0[kStrokePlaneCompliance];
    for (int i = 0; i < 2; ++i) {
      const double z = x[sx::kHeave + i], zd = x[sx::kHeaveDot + i];
      const double Fz = wingF[i].z();
      heave_acc[i] = Fz / p.wing_mass - wn * wn * z - 2.0 * ef.p1[kStrokePlaneCompliance] * wn * zd;
      const V3 Fh(0, 0, -p.wing_mass * heave_acc[i]);  // inertial force of the heaving wing
      Q.segment<3>(0) += Fh;
      Q.segment<3>(3) += k.w[i].h.cross(Fh);
    }
  }

  // ---- dampers: quadratic flat-plate drag at their centres (sec. 5.4)
  for (int j = 0; j < p.n_damper_plates; ++j) {
    const V3 pc(p.damper_center[3 * j], p.damper_center[3 * j + 1], p.damper_center[3 * j + 2]);
    const V3 nd(p.damper_normal[3 * j], p.damper_normal[3 * j + 1], p.damper_normal[3 * j + 2]);
    const V3 vrel = k.v + k.om.cross(pc) - k.windB;
    const double vn = nd.dot(vrel);
    const V3 F = -0.5 * p.rho * p.damper_cd * p.damper_area[j] * std::abs(vn) * vn * nd;
    Q.segment<3>(0) += F;
    Q.segment<3>(3) += pc.cross(F);
  }

  // ---- ground contact (free flight): penalty normal force with regularised Coulomb friction
  if (free) {
    const V3 X(x[sx::kPos], x[sx::kPos + 1], x[sx::kPos + 2]);
    for (int j = 0; j < p.n_contacts; ++j) {
      const V3 pc(p.contact_points[3 * j], p.contact_points[3 * j + 1], p.contact_points[3 * j + 2]);
      const V3 pw = X + k.Rq * pc;
      if (pw.z() >= 0) continue;
      const V3 vw = k.Rq * (k.v + k.om.cross(pc));
      out.contact = 1;
      out.contact_speed = std::max(out.contact_speed, -vw.z());
      const double Fn = std::max(0.0, -p.ground_k * pw.z() - p.ground_c * vw.z());
      const double vtx = vw.x(), vty = vw.y();
      const double vts = std::sqrt(vtx * vtx + vty * vty + 1e-4);  // 1 cm/s regularisation
      const V3 Fw(-p.ground_mu * Fn * vtx / vts, -p.ground_mu * Fn * vty / vts, Fn);
      const V3 FB = k.Rq.transpose() * Fw;
      Q.segment<3>(0) += FB;
      Q.segment<3>(3) += pc.cross(FB);
    }
  }

  // ---- actuators (eq. 2.4), springs, flexures and stoppers
  const double eta = gearbox_efficiency(p);
  for (int i = 0; i < 2; ++i) {
    double V;
    if (d.raw) {
      // raw volts, or the voltage the current loop holds over this substep (set by the engine)
      V = std::clamp(d.v_raw[i], -p.V_supply, p.V_supply);
    } else {
      V = commanded_voltage(p, d, x, i);
    }
    const double Rw = winding_resistance(p, x[sx::kTw + i]);
    double I = 0.0;
    if (p.motor_connected) I = (V - p.k_a[i] * p.gear_ratio * k.thd[i]) / Rw;
    else V = p.k_a[i] * p.gear_ratio * k.thd[i];  // open-circuit terminal voltage = back-EMF
    const double tau_m = eta * p.gear_ratio * p.k_a[i] * I - p.b_m[i] * k.thd[i];
    out.voltage[i] = V;
    out.current[i] = I;
    out.p_elec[i] = p.motor_connected ? V * I : 0.0;
    out.motor_torque[i] = tau_m;
    Q(6 + 2 * i) += tau_m + spring_torque(p, k.th[i]);
    if (p.wing_model[i] != static_cast<int>(WingModel::ProofMass)) {
      Q(7 + 2 * i) += -p.K_w * k.ph[i] - p.b_w * k.phd[i] + stopper_torque(p, k.ph[i], k.phd[i], out.stopper);
    }
    // thermal nodes and effective speed
    double dTw, dTc;
    thermal_rates(p, I, x[sx::kOmegaEff + i], x[sx::kTw + i], x[sx::kTc + i], dTw, dTc);
    dx[sx::kTw + i] = dTw;
    dx[sx::kTc + i] = dTc;
    dx[sx::kOmegaEff + i] = (std::abs(k.thd[i]) * 30.0 / kPi - x[sx::kOmegaEff + i]) / p.omega_filter_tau;
    dx[sx::kDrivePhase + i] = 2.0 * kPi * d.freq[i];
    dx[sx::kHeave + i] = heave_on ? x[sx::kHeaveDot + i] : 0.0;
    dx[sx::kHeaveDot + i] = heave_on ? heave_acc[i] : 0.0;
  }

  // ---- solve for the accelerations
  V10 rhs = Q + G - h;
  V10 ud = V10::Zero();
  bool locked[10] = {false};
  for (int i = 0; i < 2; ++i)
    if (p.wing_model[i] == static_cast<int>(WingModel::ProofMass)) locked[7 + 2 * i] = true;
  if (free) {
    for (int j = 0; j < 10; ++j)
      if (locked[j]) { M.row(j).setZero(); M.col(j).setZero(); M(j, j) = 1.0; rhs(j) = 0.0; }
    ud = M.llt().solve(rhs);  // M is symmetric positive definite
  } else if (presc) {
    ud(6) = thdd_p[0]; ud(7) = phdd_p[0]; ud(8) = thdd_p[1]; ud(9) = phdd_p[1];
  } else {
    Eigen::Matrix4d Mw = M.block<4, 4>(6, 6);
    Eigen::Vector4d rw = rhs.segment<4>(6);
    for (int j = 6; j < 10; ++j)
      if (locked[j]) { Mw.row(j - 6).setZero(); Mw.col(j - 6).setZero(); Mw(j - 6, j - 6) = 1.0; rw(j - 6) = 0.0; }
    ud.segment<4>(6) = Mw.llt().solve(rw);
  }

  // ---- load cell (clamped modes): wrench the vehicle applies to the clamp, gravity tared
  if (!free) {
    const Eigen::Matrix<double, 6, 1> W = Q.segment<6>(0) - h.segment<6>(0) - M.block<6, 4>(0, 6) * ud.segment<4>(6);
    for (int j = 0; j < 3; ++j) { out.lc_force[j] = W(j); out.lc_torque[j] = W(3 + j); }
  } else {
    for (int j = 0; j < 3; ++j) { out.lc_force[j] = 0.0; out.lc_torque[j] = 0.0; }
  }
  // aerodynamic force per wing including the added-mass force -sum m_j a_n,j n (eq. 2.11)
  for (int i = 0; i < 2; ++i)
    if (add_on[i]) {
      V8 ul;
      ul << ud.segment<6>(0), ud(6 + 2 * i), ud(7 + 2 * i);
      wingF[i] -= addW1[i].dot(addB[i].transpose() * ul + addE[i]) * k.w[i].n;
    }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) out.wing_force[3 * i + j] = wingF[i](j);

  // ---- kinematic rates
  const double* q = x + sx::kQuat;
  if (free) {
    const V3 Xd = k.Rq * k.v;
    for (int j = 0; j < 3; ++j) dx[sx::kPos + j] = Xd(j);
    const double wx = k.om.x(), wy = k.om.y(), wz = k.om.z();
    dx[sx::kQuat + 0] = 0.5 * (-q[1] * wx - q[2] * wy - q[3] * wz);
    dx[sx::kQuat + 1] = 0.5 * (q[0] * wx + q[2] * wz - q[3] * wy);
    dx[sx::kQuat + 2] = 0.5 * (q[0] * wy - q[1] * wz + q[3] * wx);
    dx[sx::kQuat + 3] = 0.5 * (q[0] * wz + q[1] * wy - q[2] * wx);
    for (int j = 0; j < 3; ++j) { dx[sx::kVel + j] = ud(j); dx[sx::kOmega + j] = ud(3 + j); }
  } else {
    for (int j = 0; j < 13; ++j) dx[j] = 0.0;
  }
  for (int i = 0; i < 2; ++i) {
    if (presc) {
      dx[sx::kTheta + i] = dx[sx::kPhi + i] = dx[sx::kThetaDot + i] = dx[sx::kPhiDot + i] = 0.0;
    } else {
      dx[sx::kTheta + i] = k.thd[i];
      dx[sx::kPhi + i] = k.phd[i];
      dx[sx::kThetaDot + i] = ud(6 + 2 * i);
      dx[sx::kPhiDot + i] = ud(7 + 2 * i);
    }
  }
}

double mechanical_energy(const VehicleParams& p, const double* x) {
  Drive d;
  Kin k;
  double a[2], b[2];
  fill_kinematics(p, d, 0.0, x, k, a, b);
  M10 M;
  V10 h, G;
  assemble_rigid(p, k, M, h, G);
  double E = 0.5 * k.u.dot(M * k.u);
  for (int i = 0; i < 2; ++i) {
    E += spring_energy(p, k.th[i]);
    if (p.wing_model[i] == static_cast<int>(WingModel::ProofMass)) continue;
    E += 0.5 * p.K_w * k.ph[i] * k.ph[i];
    const double ex = std::abs(k.ph[i]) - p.phi_stop;
    if (p.stoppers_on && ex > 0) E += 0.5 * p.k_stop * ex * ex;
  }
  if (p.gravity_on) {
    const V3 X(x[sx::kPos], x[sx::kPos + 1], x[sx::kPos + 2]);
    auto pe = [&](double m, const V3& pb) { return m * p.g * (X + k.Rq * pb).z(); };
    E += pe(p.body_mass, V3(p.body_com[0], p.body_com[1], p.body_com[2]));
    for (int i = 0; i < 2; ++i) {
      if (p.wing_model[i] == static_cast<int>(WingModel::ProofMass)) continue;
      E += pe(p.wing_mass, k.w[i].h + k.w[i].R * V3(p.wing_com[0], p.wing_com[1], p.wing_com[2]));
    }
  }
  return E;
}

}  // namespace fwmav
