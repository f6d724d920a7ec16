// Quasi-steady aerodynamic coefficients (thesis sec. 2.3, eq. 2.8-2.11).
#pragma once
#include <cmath>

namespace fwmav {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Dickinson, Lehmann & Sane (1999), alpha in radians (the published fit uses degrees):
// C_L = 0.225 + 1.58 sin(2.13 alpha - 7.20 deg), C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg).
inline double lift_coefficient(double alpha) {
  return 0.225 + 1.58 * std::sin(2.13 * alpha - 7.20 * kDeg);
}
inline double drag_coefficient(double alpha) {
  return 1.92 - 1.55 * std::cos(2.04 * alpha - 9.82 * kDeg);
}
// Sane & Dickinson (2002): C_rot = pi (0.75 - x0_hat), x0_hat = pitch axis / chord from the LE.
inline double rotational_coefficient(double x0_hat) { return kPi * (0.75 - x0_hat); }

}  // namespace fwmav
