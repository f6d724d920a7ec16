// Quaternion helpers of the per-control-period kernels (averaged.cpp, mocap.cpp): w, x, y, z order,
// body to world, as python/fwmav_swarm/swarm.py and control/sensing.py use them.
#pragma once

#include <algorithm>
#include <cmath>

namespace fwmav {

// out = a * b (Hamilton product); out may not alias a or b
inline void quat_mul(const double* a, const double* b, double* out) {
  out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// the rotation by the vector r [rad] as a quaternion: (cos |r|/2, sin(|r|/2) r / |r|); the
// direction factor sin(|r|/2) / |r| is `small` where |r| <= 1e-12 (sensing uses 0.5, the limit;
// the averaged body's step uses 1 with r already halved)
inline void rotation_quat(const double* r, double half_angle_scale, double small, double* out) {
  const double ang = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  const double half = half_angle_scale * ang;
  const double s = ang > 1e-12 ? std::sin(half) / std::max(ang, 1e-12) : small;
  out[0] = std::cos(half);
  out[1] = r[0] * s;
  out[2] = r[1] * s;
  out[3] = r[2] * s;
}

}  // namespace fwmav
