#include "fwmav/mocap.hpp"

#include <algorithm>
#include <cmath>

namespace fwmav {

void noisy_euler(int n, const double* quat, const double* rot, double* euler) {
  for (int i = 0; i < n; ++i) {
    const double* q = quat + 4 * i;
    const double* r = rot + 3 * i;
    // the noise rotation as a quaternion (sensing._small_rotation_quat)
    const double ang = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double half = 0.5 * ang;
    const double s = ang > 1e-12 ? std::sin(half) / std::max(ang, 1e-12) : 0.5;
    const double d0 = std::cos(half), d1 = r[0] * s, d2 = r[1] * s, d3 = r[2] * s;
    const double w = q[0] * d0 - q[1] * d1 - q[2] * d2 - q[3] * d3;
    const double x = q[0] * d1 + q[1] * d0 + q[2] * d3 - q[3] * d2;
    const double y = q[0] * d2 - q[1] * d3 + q[2] * d0 + q[3] * d1;
    const double z = q[0] * d3 + q[1] * d2 - q[2] * d1 + q[3] * d0;
    double* e = euler + 3 * i;
    e[0] = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
    e[1] = std::asin(std::min(std::max(2 * (w * y - z * x), -1.0), 1.0));
    e[2] = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  }
}

}  // namespace fwmav
