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
// Both coefficients at once for alpha in [0, pi/2], from degree-18 Chebyshev expansions of the two
// formulas above (max deviation 1.3e-15 for C_L and 7.5e-15 for C_D over the interval, checked in
// cpp/tests): the blade-element loop calls this instead of two libm calls per strip.
// A template so that the lane code (T = Pack<W>, pack.hpp) evaluates the same polynomial.
template <class T>
inline void lift_drag_coefficients(T alpha, T& CL, T& CD) {
  static constexpr double cl[19] = {0.8783392911298448, 0.04288542333592023, -0.8689196509539044,
      -0.006076857490413897, 0.055926093210303486, 0.0002258405283880371, -0.0013589020549002258,
      -3.875570060686927e-06, 1.7364728697247988e-05, 3.833255154815275e-08, -1.3693097633257038e-07,
      -2.4669381449907306e-10, 7.329678362793202e-10, 1.1157697572889747e-12, -2.837919957511902e-12,
      -3.760150086033096e-15, 8.402635312689343e-15, 5.843279076974508e-17, -8.764918615461762e-17};
  static constexpr double cd[19] = {1.8217901188224181, 1.7500689839987145, 0.11137858497342822,
      -0.22344618926136373, -0.006519112317977597, 0.0075778819958636804, 0.00014479515053997689,
      -0.00011898612308695804, -1.6940031058834244e-06, 1.0779209913897903e-06, 1.2238604235311582e-08,
      -6.35701888790071e-09, -6.004248560331187e-11, 2.6354532591342735e-11, 2.1435484965973285e-13,
      -7.988931154039547e-14, 7.47939721852737e-16, 1.0751633501633095e-15, 7.47939721852737e-16};
  const T x = 4.0 * alpha / kPi - 1.0;  // [0, pi/2] -> [-1, 1]
  T t0 = 1.0, t1 = x;
  CL = cl[0] + cl[1] * x;
  CD = cd[0] + cd[1] * x;
  for (int k = 2; k < 19; ++k) {
    const T t2 = 2.0 * x * t1 - t0;
    CL += cl[k] * t2;
    CD += cd[k] * t2;
    t0 = t1;
    t1 = t2;
  }
}

// Sane & Dickinson (2002): C_rot = pi (0.75 - x0_hat), x0_hat = pitch axis / chord from the LE.
inline double rotational_coefficient(double x0_hat) { return kPi * (0.75 - x0_hat); }

}  // namespace fwmav
