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
// Both coefficients at once for alpha in [0, pi/2], the blade-element loop's form of the two
// formulas above (same polynomials in every lane width, so Pack<1> and Pack<W> agree bitwise):
//   sin(2.13 alpha - 7.20 deg) = cos(w),  w = 2.13 alpha - (7.20 deg + pi/2)  in [-1.70, 1.65],
//   cos(2.04 alpha - 9.82 deg) = sin(v),  v = (9.82 deg + pi/2) - 2.04 alpha  in [-1.47, 1.75],
// cos(w) = P(w^2) and sin(v) = v S(v^2) with P, S of degree 8, least-squares fits of cos(sqrt z)
// and sin(sqrt z) / sqrt z on z in [0, 1.02 * 3.04] (computed at 40 digits, rounded to double).
// Max deviation from the libm formulas over the interval: 6.7e-16 for C_L, 8.9e-16 for C_D (as
// close to the exact values as libm's own; checked in cpp/tests), evaluated by Estrin's scheme;
// before, 17 three-term Chebyshev recurrences (degree 18 on the whole interval).
template <class T>
inline void lift_drag_coefficients(T alpha, T& CL, T& CD) {
  static constexpr double pc[9] = {1.0, -0.499999999999999, 0.04166666666665734, -0.00138888888885623,
      2.4801587244315365e-05, -2.7557313580091504e-07, 2.087643005689641e-09, -1.1459693270102643e-11,
      4.5773014504989514e-14};
  static constexpr double ps[9] = {1.0, -0.16666666666666657, 0.00833333333333262, -0.00019841269841032943,
      2.7557319184596455e-06, -2.505210470511216e-08, 1.6058841711797978e-10, -7.640685648438703e-13,
      2.6991306339493028e-15};
  constexpr double kShiftL = 7.20 * kDeg + 0.5 * kPi, kShiftD = 9.82 * kDeg + 0.5 * kPi;
  const T w = 2.13 * alpha - kShiftL, v = kShiftD - 2.04 * alpha;
  const T zw = w * w, zv = v * v;
  // Estrin's scheme (pairs, then powers z^2, z^4, z^8): 4 dependent steps instead of Horner's 8
  const auto poly8 = [](const double* q, T z) {
    const T z2 = z * z, z4 = z2 * z2;
    const T a01 = q[0] + q[1] * z, a23 = q[2] + q[3] * z, a45 = q[4] + q[5] * z, a67 = q[6] + q[7] * z;
    return T((a01 + a23 * z2) + ((a45 + a67 * z2) + q[8] * z4) * z4);
  };
  const T c = poly8(pc, zw), s = poly8(ps, zv);
  CL = 0.225 + 1.58 * c;
  CD = 1.92 - 1.55 * (v * s);
}

// Sane & Dickinson (2002): C_rot = pi (0.75 - x0_hat), x0_hat = pitch axis / chord from the LE.
inline double rotational_coefficient(double x0_hat) { return kPi * (0.75 - x0_hat); }

}  // namespace fwmav
