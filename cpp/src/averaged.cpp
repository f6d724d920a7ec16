// One control period of the averaged-fidelity vehicles (averaged.hpp). The equations, in the order
// python/fwmav_swarm/averaged.py's NumPy twin (AveragedSwarm, reference=True) evaluates them:
// the wrench and motor maps of the held commands, then per step the rigid body (semi-implicit
// Euler: rates and velocity first, attitude and position with the new ones), the thermal nodes
// (eq. 3.3-3.5), the ground; after the steps the snapshots, the thermal and divergence events and
// the accumulators.
#include "fwmav/averaged.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "fwmav/engine.hpp"
#include "fwmav/params.hpp"
#include "fwmav/quaternion.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace fwmav {
namespace {

constexpr int kHist = 12;   // per step end: pos 3, quat 4, omega 3, T_case 2

// rows of R (body to world) from the quaternion w, x, y, z
inline void rotation(const double* q, double R[3][3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  R[0][0] = 1 - 2 * (y * y + z * z); R[0][1] = 2 * (x * y - w * z); R[0][2] = 2 * (x * z + w * y);
  R[1][0] = 2 * (x * y + w * z); R[1][1] = 1 - 2 * (x * x + z * z); R[1][2] = 2 * (y * z - w * x);
  R[2][0] = 2 * (x * z - w * y); R[2][1] = 2 * (y * z + w * x); R[2][2] = 1 - 2 * (x * x + y * y);
}

// the quadratic basis [1, a, b, a^2, a b, b^2], a = V_pp, b = V_b - 2.5, dotted with 6 coefficients
inline double surface(const double* c, double vpp, double vb) {
  const double a = vpp, b = vb - kAveragedNeutralVb;
  return c[0] + c[1] * a + c[2] * b + c[3] * (a * a) + c[4] * (a * b) + c[5] * (b * b);
}

struct PeriodInputs {
  double W[3];                  // (F_z, tau_x, tau_y) [N, N m]
  double isq[2], pel[2], om[2]; // [A^2], [W], [rpm]
};

PeriodInputs period_inputs(const AveragedArrays& a, int i) {
  PeriodInputs in{};
  for (int w = 0; w < 2; ++w) {
    const double vpp = a.vpp[2 * i + w], vb = a.vb[2 * i + w], lo = a.vpp_lo[2 * i + w];
    const double v = std::max(vpp, lo);
    const double scale = vpp < lo ? std::pow(std::max(vpp, 0.0) / lo, a.low_exponent[i]) : 1.0;
    for (int q = 0; q < 3; ++q) in.W[q] += surface(a.wrench_coef + 36 * i + 18 * w + 6 * q, v, vb) * scale;
    const double isq = std::max(surface(a.current_sq_coef + 12 * i + 6 * w, vpp, vb), 0.0);
    in.pel[w] = std::max(surface(a.p_elec_coef + 12 * i + 6 * w, vpp, vb), 0.0);
    in.om[w] = std::max(surface(a.omega_eff_coef + 12 * i + 6 * w, vpp, vb), 0.0);
    in.isq[w] = (vpp <= 0.0 && vb == kAveragedNeutralVb) ? 0.0 : isq;   // motors off: no current
  }
  in.W[0] *= a.flight_lift[i];
  return in;
}

// one semi-implicit Euler step of h, then the ground
void integrate(const AveragedArrays& a, int i, double h, const PeriodInputs& in) {
  double* p = a.pos + 3 * i;
  double* v = a.vel + 3 * i;
  double* w = a.omega + 3 * i;
  double* q = a.quat + 4 * i;
  const double* wind = a.wind + 3 * i;
  const double* D = a.force_damping + 9 * i;
  const double* C = a.torque_velocity + 9 * i;
  const double* I = a.inertia + 3 * i;
  const double* rd = a.rate_damping + 3 * i;
  double R[3][3];
  rotation(q, R);
  double va[3], F[3], tau[3], acc[3], wn[3], vn[3];
  for (int j = 0; j < 3; ++j) va[j] = v[j] - (R[0][j] * wind[0] + R[1][j] * wind[1] + R[2][j] * wind[2]);
  for (int j = 0; j < 3; ++j) {
    F[j] = D[3 * j] * va[0] + D[3 * j + 1] * va[1] + D[3 * j + 2] * va[2];
    tau[j] = C[3 * j] * va[0] + C[3 * j + 1] * va[1] + C[3 * j + 2] * va[2];
  }
  F[2] += in.W[0];
  const double g = a.gravity[i], m = a.mass[i];
  const double wxv[3] = {w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0]};
  const double Iw[3] = {I[0] * w[0], I[1] * w[1], I[2] * w[2]};
  const double wxIw[3] = {w[1] * Iw[2] - w[2] * Iw[1], w[2] * Iw[0] - w[0] * Iw[2], w[0] * Iw[1] - w[1] * Iw[0]};
  for (int j = 0; j < 3; ++j) {
    acc[j] = F[j] / m - g * R[2][j] - wxv[j];
    tau[j] = tau[j] + rd[j] * w[j] - wxIw[j];
  }
  tau[0] += in.W[1];
  tau[1] += in.W[2];
  for (int j = 0; j < 3; ++j) {
    wn[j] = w[j] + h * tau[j] / I[j];
    vn[j] = v[j] + h * acc[j];
  }
  // attitude: q <- q (cos |h wn / 2|, sin |h wn / 2| wn / |wn|), normalised
  const double half[3] = {0.5 * h * wn[0], 0.5 * h * wn[1], 0.5 * h * wn[2]};
  double dq[4], qn[4];
  rotation_quat(half, 1.0, 1.0, dq);
  quat_mul(q, dq, qn);
  const double qnorm = std::sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3]);
  for (int j = 0; j < 3; ++j) p[j] += h * (R[j][0] * vn[0] + R[j][1] * vn[1] + R[j][2] * vn[2]);
  for (int j = 0; j < 4; ++j) q[j] = qn[j] / qnorm;
  for (int j = 0; j < 3; ++j) { w[j] = wn[j]; v[j] = vn[j]; }
  // thermal nodes of both motors
  for (int k = 0; k < 2; ++k) {
    double& Tw = a.T_winding[2 * i + k];
    double& Tc = a.T_case[2 * i + k];
    const double Rw = a.R0[i] * (1.0 + a.alpha[i] * (Tw - a.T0[i]));
    const double R12 = std::max(a.R12_0[i] - a.convection[i] * in.om[k], a.R12_min[i]);
    const double q12 = (Tw - Tc) / R12;
    const double dTw = (in.isq[k] * Rw - q12) / a.C1[i];
    const double dTc = (q12 + a.bushing_heat[i] * in.om[k] - (Tc - a.T_amb[i]) / a.R_case[i]) / a.C23[i];
    Tw += h * dTw;
    Tc += h * dTc;
  }
  // ground: the lowest contact point at or below z = 0 puts the vehicle upright at rest at its
  // resting height (yaw kept); a first contact sinking faster than the crash speed is a crash
  rotation(q, R);
  const double* c = a.contacts + 3 * a.n_contacts * i;
  double low = INFINITY;
  for (int k = 0; k < a.n_contacts; ++k)
    low = std::min(low, R[2][0] * c[3 * k] + R[2][1] * c[3 * k + 1] + R[2][2] * c[3 * k + 2]);
  std::int64_t& ev = a.events[i];
  const std::int64_t gc = kEvGroundContact, ld = kEvLanded;
  if (p[2] + low <= 0.0) {
    const double vz = R[2][0] * v[0] + R[2][1] * v[1] + R[2][2] * v[2];
    if ((ev & gc) == 0 && -vz > a.crash_speed[i]) ev |= kEvCrashed;
    const double yaw = std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
    q[0] = std::cos(yaw / 2); q[1] = 0.0; q[2] = 0.0; q[3] = std::sin(yaw / 2);
    p[2] = a.rest_height[i];
    for (int j = 0; j < 3; ++j) { v[j] = 0.0; w[j] = 0.0; }
    ev |= gc | ld;
  } else {
    ev &= ~(gc | ld);
  }
}

void store(const AveragedArrays& a, int i, double* hs) {
  for (int j = 0; j < 3; ++j) hs[j] = a.pos[3 * i + j];
  for (int j = 0; j < 4; ++j) hs[3 + j] = a.quat[4 * i + j];
  for (int j = 0; j < 3; ++j) hs[7 + j] = a.omega[3 * i + j];
  for (int j = 0; j < 2; ++j) hs[10 + j] = a.T_case[2 * i + j];
}

// the whole period of vehicle i; not inlined into the loop over vehicles, so that every vehicle runs
// the same instructions whatever the batch (no vectorisation across vehicles with other roundings)
[[gnu::noinline]] void step_vehicle(const AveragedArrays& a, int i, int n, int k, double dt, int n_sub,
                                    const std::int64_t* at, int n_at, double* snap, std::vector<double>& hist) {
  const PeriodInputs in = period_inputs(a, i);
  for (int w = 0; w < 2; ++w) {
    a.current[2 * i + w] = std::sqrt(in.isq[w]);
    a.p_elec[2 * i + w] = in.pel[w];
    a.omega_eff[2 * i + w] = in.om[w];
  }
  const bool live = a.active[i] != 0;
  const double h = n_sub ? k * dt / n_sub : 0.0;
  if (n_at) {
    hist.resize(static_cast<std::size_t>(kHist) * (n_sub + 1));
    store(a, i, hist.data());
  }
  for (int s = 0; s < n_sub; ++s) {
    if (live) integrate(a, i, h, in);
    if (n_at) store(a, i, hist.data() + kHist * (s + 1));
  }
  const double t0 = a.time[i];
  if (live) a.time[i] = t0 + k * dt;
  using E = Engine;
  for (int j = 0; j < n_at; ++j) {
    double* row = snap + (static_cast<std::size_t>(j) * n + i) * E::kSnapWidth;
    const double x = static_cast<double>(at[j]) / k * n_sub;
    const int lo = std::min(static_cast<int>(std::floor(x)), n_sub - 1);
    const double f = x - lo;
    const double* H0 = hist.data() + kHist * lo;
    const double* H1 = H0 + kHist;
    double v[kHist];
    for (int c = 0; c < kHist; ++c) v[c] = (1.0 - f) * H0[c] + f * H1[c];
    const double qn = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
    for (int c = 0; c < E::kSnapWidth; ++c) row[c] = 0.0;
    row[E::kSnapTime] = t0 + (live ? at[j] * dt : 0.0);
    for (int c = 0; c < 3; ++c) row[E::kSnapPos + c] = v[c];
    for (int c = 0; c < 4; ++c) row[E::kSnapQuat + c] = v[3 + c] / qn;
    for (int c = 0; c < 3; ++c) row[E::kSnapOmega + c] = v[7 + c];
    for (int c = 0; c < 2; ++c) row[E::kSnapTc + c] = v[10 + c];
    for (int c = 0; c < 2; ++c) row[E::kSnapCurrent + c] = a.current[2 * i + c];
  }
  if (!live) return;
  std::int64_t& ev = a.events[i];
  if (std::max(a.T_case[2 * i], a.T_case[2 * i + 1]) > a.case_limit[i]) ev |= kEvCaseLimit;
  if (std::max(a.T_winding[2 * i], a.T_winding[2 * i + 1]) > a.winding_limit[i]) ev |= kEvWindingLimit;
  bool finite = true;
  for (int j = 0; j < 3; ++j) finite = finite && std::isfinite(a.pos[3 * i + j]) && std::isfinite(a.vel[3 * i + j]);
  for (int j = 0; j < 4; ++j) finite = finite && std::isfinite(a.quat[4 * i + j]);
  if (!finite) {
    ev |= kEvDiverged;
    a.active[i] = 0;
  }
  const double T = k * dt;
  a.acc_time[i] += T;
  for (int w = 0; w < 2; ++w) {
    a.acc_p_elec[2 * i + w] += in.pel[w] * T;
    a.acc_current_sq[2 * i + w] += in.isq[w] * T;
  }
}

}  // namespace

void averaged_step(int n, const AveragedArrays& a, int k, double dt, int n_sub, const std::int64_t* at, int n_at,
                   double* snap, int n_threads) {
  if (k < 0) throw std::invalid_argument("number of substeps must be >= 0");
  if (n_sub < (k > 0 ? 1 : 0)) throw std::invalid_argument("n_sub must be >= 1 when k > 0");
  for (int j = 0; j < n_at; ++j) {
    if (at[j] < 1 || at[j] > k) throw std::invalid_argument("snapshot substeps must lie in 1..k");
    if (j > 0 && at[j] < at[j - 1]) throw std::invalid_argument("snapshot substeps must be ascending");
  }
  if (n_at && snap == nullptr) throw std::invalid_argument("no snapshot buffer");
#ifdef _OPENMP
  const int nt = n_threads > 0 ? n_threads : omp_get_num_procs();
#else
  const int nt = 1;
  (void)n_threads;
#endif
  // a vehicle's period is ~1 us (3 steps, 5 snapshots): below ~500 vehicles waking the thread team costs more
  const bool parallel = nt > 1 && static_cast<long>(n) * (n_sub + 1) >= 2000;
#pragma omp parallel num_threads(nt) if (parallel)
  {
    std::vector<double> hist;
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) step_vehicle(a, i, n, k, dt, n_sub, at, n_at, snap, hist);
  }
  (void)nt;
}

}  // namespace fwmav
