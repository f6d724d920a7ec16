// Newton's method for the wrench inversion (inversion.hpp), written as Calibration.invert's NumPy
// twin computes it: the residual and Jacobian from the surfaces' coefficients, the 3 x 3 step by
// Cramer's rule (the pseudo-inverse where the Jacobian is near singular), box projection.
#include "fwmav/inversion.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace fwmav {
namespace {

constexpr double kNeutral = 2.5;   // [V] driver bias of zero output (motor_driver.DRIVER_NEUTRAL_V)

// J dx = r for J with columns j0, j1, j2 (as control.calibration._solve3)
void solve3(const double* j0, const double* j1, const double* j2, const double* r, double* dx) {
  const double a0 = j0[0], a1 = j0[1], a2 = j0[2], b0 = j1[0], b1 = j1[1], b2 = j1[2];
  const double c0 = j2[0], c1 = j2[1], c2 = j2[2], r0 = r[0], r1 = r[1], r2 = r[2];
  const double m0 = b1 * c2 - b2 * c1, m1 = b2 * c0 - b0 * c2, m2 = b0 * c1 - b1 * c0;
  const double det = a0 * m0 + a1 * m1 + a2 * m2;
  const double scale = std::sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2) * (c0 * c0 + c1 * c1 + c2 * c2));
  if (std::abs(det) > 1e-12 * std::max(scale, 1e-300)) {
    const double inv = 1.0 / det;
    dx[0] = (r0 * m0 + r1 * m1 + r2 * m2) * inv;
    dx[1] = (a0 * (r1 * c2 - r2 * c1) + a1 * (r2 * c0 - r0 * c2) + a2 * (r0 * c1 - r1 * c0)) * inv;
    dx[2] = (a0 * (b1 * r2 - b2 * r1) + a1 * (b2 * r0 - b0 * r2) + a2 * (b0 * r1 - b1 * r0)) * inv;
    return;
  }
  // the pseudo-inverse (numpy.linalg.pinv's cut-off: singular values below 1e-15 of the largest)
  Eigen::Matrix3d J;
  J << a0, b0, c0, a1, b1, c1, a2, b2, c2;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  Eigen::Vector3d sinv = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k)
    if (s[k] > 1e-15 * s[0]) sinv[k] = 1.0 / s[k];
  const Eigen::Vector3d d = svd.matrixV() * sinv.asDiagonal() * svd.matrixU().transpose() * Eigen::Vector3d(r0, r1, r2);
  for (int k = 0; k < 3; ++k) dx[k] = d[k];
}

// one projected Newton step of agent i from x to xn; returns the largest change of a command [V].
// Not inlined into the loops over agents: every agent runs the same instructions whatever the batch.
[[gnu::noinline]] double newton_step(const double* coef, const double* target, const double* lo, const double* hi,
                                     const double* x, double* xn) {
  const double b = x[2] - kNeutral;
  double f[3], ja[2][3], jb[3];
  for (int q = 0; q < 3; ++q) {
    double fs[2], jbs[2];
    for (int w = 0; w < 2; ++w) {
      const double* c = coef + 18 * w + 6 * q;
      const double a = x[w];
      fs[w] = c[0] + a * (c[1] + c[3] * a + c[4] * b) + b * (c[2] + c[5] * b);
      ja[w][q] = c[1] + 2.0 * c[3] * a + c[4] * b;
      jbs[w] = c[2] + c[4] * a + 2.0 * c[5] * b;
    }
    f[q] = (fs[0] + fs[1]) - target[q];
    jb[q] = jbs[0] + jbs[1];
  }
  const double r[3] = {-f[0], -f[1], -f[2]};
  double dx[3];
  solve3(ja[0], ja[1], jb, r, dx);
  for (int k = 0; k < 3; ++k) xn[k] = std::min(std::max(x[k] + dx[k], lo[k]), hi[k]);
  const double half = std::max(std::max(xn[0], xn[1]), 0.0) / 2;
  xn[2] = std::min(std::max(xn[2], half), 5.0 - half);
  double moved = 0.0;
  bool nan = false;   // a NaN step counts as moving (as in NumPy, where max() propagates it)
  for (int k = 0; k < 3; ++k) {
    const double d = std::abs(xn[k] - x[k]);
    nan = nan || std::isnan(d);
    moved = std::max(moved, d);
  }
  return nan ? NAN : moved;
}

// the command box of agent i: the calibrated range widened (V_pp >= 0; V_b within both wings' ranges)
void box(const double* vr, const double* br, double ext_vpp, double ext_vb, double* lo, double* hi) {
  lo[0] = std::max(vr[0] - ext_vpp, 0.0);
  lo[1] = std::max(vr[2] - ext_vpp, 0.0);
  lo[2] = std::max(br[0], br[2]) - ext_vb;
  hi[0] = vr[1] + ext_vpp;
  hi[1] = vr[3] + ext_vpp;
  hi[2] = std::min(br[1], br[3]) + ext_vb;
}

}  // namespace

void invert_wrench(int n, const double* coef, const double* target, const double* points_vpp, const double* points_vb,
                   int n_points, double ext_vpp, double ext_vb, const double* v_trim, int iterations, int group_size,
                   const InversionOut& out) {
  const std::size_t n3 = 3 * static_cast<std::size_t>(n), n4 = 4 * static_cast<std::size_t>(n);
  std::vector<double> lo(n3), hi(n3), vpp_range(n4), vb_range(n4);   // (n, 2 wings, [min, max]) of the grid
  double* x = out.x;
  for (int i = 0; i < n; ++i) {
    for (int w = 0; w < 2; ++w) {
      const double* pv = points_vpp + (2 * static_cast<std::size_t>(i) + w) * n_points;
      const double* pb = points_vb + (2 * static_cast<std::size_t>(i) + w) * n_points;
      double* r = &vpp_range[4 * i + 2 * w];
      double* rb = &vb_range[4 * i + 2 * w];
      r[0] = r[1] = pv[0];
      rb[0] = rb[1] = pb[0];
      for (int k = 1; k < n_points; ++k) {
        r[0] = std::min(r[0], pv[k]); r[1] = std::max(r[1], pv[k]);
        rb[0] = std::min(rb[0], pb[k]); rb[1] = std::max(rb[1], pb[k]);
      }
    }
    box(&vpp_range[4 * i], &vb_range[4 * i], ext_vpp, ext_vb, &lo[3 * i], &hi[3 * i]);
    x[3 * i] = v_trim[2 * i];
    x[3 * i + 1] = v_trim[2 * i + 1];
    x[3 * i + 2] = kNeutral;
  }
  const int G = (group_size <= 0 || group_size >= n) ? n : group_size;
  for (int g0 = 0; g0 < n; g0 += G) {
    const int g1 = std::min(n, g0 + G);
    for (int it = 0; it < iterations; ++it) {
      double moved = 0.0;
      bool nan = false;
      for (int i = g0; i < g1; ++i) {
        double xn[3];
        const double m = newton_step(coef + 36 * i, target + 3 * i, &lo[3 * i], &hi[3 * i], x + 3 * i, xn);
        nan = nan || std::isnan(m);
        moved = std::max(moved, m);
        for (int k = 0; k < 3; ++k) x[3 * i + k] = xn[k];
      }
      if (!nan && moved <= 1e-13) break;
    }
  }
  // the wrench there, and whether the request is met inside the calibrated box
  const double tol = 1e-9, scale[3] = {1e-4, 1e-7, 1e-7};
  for (int i = 0; i < n; ++i) {
    const double* xi = x + 3 * i;
    const double* vr = &vpp_range[4 * i];
    const double* br = &vb_range[4 * i];
    double* ach = out.achieved + 3 * i;
    for (int q = 0; q < 3; ++q) {
      const double b = xi[2] - kNeutral;
      double s = 0.0;
      for (int w = 0; w < 2; ++w) {
        const double* c = coef + 36 * i + 18 * w + 6 * q;
        const double a = xi[w];
        s += c[0] + c[1] * a + c[2] * b + c[3] * (a * a) + c[4] * (a * b) + c[5] * (b * b);
      }
      ach[q] = s;
    }
    bool pinned = false, missed = false;
    for (int k = 0; k < 3; ++k) pinned = pinned || xi[k] <= lo[3 * i + k] + tol || xi[k] >= hi[3 * i + k] - tol;
    for (int q = 0; q < 3; ++q) missed = missed || std::abs(target[3 * i + q] - ach[q]) > scale[q];
    const bool beyond = xi[0] < vr[0] - tol || xi[0] > vr[1] + tol || xi[1] < vr[2] - tol || xi[1] > vr[3] + tol ||
                        xi[2] < std::max(br[0], br[2]) - tol || xi[2] > std::min(br[1], br[3]) + tol;
    out.outside[i] = pinned || beyond;
    out.saturated[i] = pinned && missed;
  }
}

}  // namespace fwmav
