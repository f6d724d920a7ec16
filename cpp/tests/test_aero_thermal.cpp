#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "fwmav/aero.hpp"
#include "fwmav/thermal.hpp"
#include "test_vehicle.hpp"

using namespace fwmav;

TEST_CASE("Dickinson coefficients at fixed angles") {
  CHECK(lift_coefficient(0.0) == doctest::Approx(0.225 + 1.58 * std::sin(-7.20 * kDeg)).epsilon(1e-14));
  CHECK(lift_coefficient(45 * kDeg) == doctest::Approx(1.80456).epsilon(1e-5));
  CHECK(drag_coefficient(45 * kDeg) == doctest::Approx(1.70375).epsilon(1e-5));
  CHECK(drag_coefficient(90 * kDeg) == doctest::Approx(3.4609).epsilon(1e-4));
  CHECK(drag_coefficient(0.0) == doctest::Approx(1.92 - 1.55 * std::cos(-9.82 * kDeg)));
  CHECK(rotational_coefficient(0.0) == doctest::Approx(0.75 * kPi));
  CHECK(rotational_coefficient(0.15) == doctest::Approx(0.60 * kPi));
}

TEST_CASE("the loop's polynomial coefficients equal the Dickinson formulas on [0, 90 deg]") {
  double worst = 0.0;
  for (int j = 0; j <= 9000; ++j) {
    const double a = 0.5 * kPi * j / 9000.0;
    double CL, CD;
    lift_drag_coefficients(a, CL, CD);
    worst = std::max(worst, std::max(std::abs(CL - lift_coefficient(a)), std::abs(CD - drag_coefficient(a))));
  }
  MESSAGE("worst deviation " << worst);
  CHECK(worst < 4e-15);  // measured 8.9e-16 (the fits are within 9e-16 of the exact values, libm within 7e-16)
}

TEST_CASE("thermal rates vanish at the analytic steady state of the linear circuit") {
  VehicleParams p = test_vehicle();
  p.effects = Effects{};  // constant R, R12 at rest, no bushing heat
  const double I = 0.24, P = I * I * p.R0;
  const double Tc = p.T_amb + P * p.R4, Tw = Tc + P * p.R12_0;
  double a, b;
  thermal_rates(p, I, 841.0, Tw, Tc, a, b);
  CHECK(std::abs(a) < 1e-12);
  CHECK(std::abs(b) < 1e-12);
  p.heatsink = 1;
  const double Rc = p.R4 * p.R_fin / (p.R4 + p.R_fin);
  thermal_rates(p, I, 841.0, p.T_amb + P * Rc + P * p.R12_0, p.T_amb + P * Rc, a, b);
  CHECK(std::abs(a) < 1e-12);
  CHECK(std::abs(b) < 1e-12);
}

TEST_CASE("winding resistance follows eq. 3.4 and R12 is clamped at 1 K/W") {
  VehicleParams p = test_vehicle();
  CHECK(winding_resistance(p, 105.0) == doctest::Approx(12.5 * (1 + 3.42e-3 * 80)));
  p.effects.on[effect::speed_dependent_convection] = 1;
  p.effects.p0[effect::speed_dependent_convection] = 0.034;
  double a, b;
  thermal_rates(p, 0.0, 5000.0, 30.0, 25.0, a, b);  // R12 would be negative at 5000 rpm
  CHECK(a == doctest::Approx(-(30.0 - 25.0) / 1.0 / p.C1));
}

TEST_CASE("heating to the case limit: heatsink about doubles the time") {
  VehicleParams p = test_vehicle();
  p.effects.on[effect::speed_dependent_convection] = 1;
  p.effects.p0[effect::speed_dependent_convection] = 0.034;
  const double t1 = thermal_time_to_case_temp(p, 0.24, 841.0, 80.0, 600.0, 1e-3);
  p.heatsink = 1;
  const double t2 = thermal_time_to_case_temp(p, 0.24, 841.0, 80.0, 600.0, 1e-3);
  CHECK(t1 == doctest::Approx(41.0).epsilon(0.1));
  CHECK(t2 / t1 == doctest::Approx(2.024).epsilon(0.1));
}
