// Current loop of sec. 6.2 (DriveMode::CurrentLoop): the digital PI and its effect in the engine.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "fwmav/dynamics.hpp"
#include "fwmav/engine.hpp"
#include "test_vehicle.hpp"

using namespace fwmav;

TEST_CASE("current_loop_update: PI law, Ohm's-law set point, saturation and anti-windup") {
  double integ = 0.0, iref = 0.0;
  // e = 5/12.5 - 0.3 = 0.1 A; V = 5 + 3*0.1 + 12500*(0.1*2e-4) = 5 + 0.3 + 0.25
  double V = current_loop_update(5.0, 12.5, 0.3, 3.0, 12500.0, 17.5, 2e-4, integ, iref);
  CHECK(iref == doctest::Approx(0.4));
  CHECK(integ == doctest::Approx(0.1 * 2e-4));
  CHECK(V == doctest::Approx(5.55));
  // zero error: output = command + integral term only
  integ = 1e-4;
  V = current_loop_update(2.5, 12.5, 0.2, 3.0, 12500.0, 17.5, 2e-4, integ, iref);
  CHECK(V == doctest::Approx(2.5 + 12500.0 * 1e-4));
  CHECK(integ == doctest::Approx(1e-4));
  // saturated in the direction of the error: output clipped, integral frozen
  integ = 1e-3;
  V = current_loop_update(17.0, 12.5, 0.0, 3.0, 12500.0, 17.5, 2e-4, integ, iref);
  CHECK(V == doctest::Approx(17.5));
  CHECK(integ == doctest::Approx(1e-3));
  // error pulling back out of saturation: integrates again
  V = current_loop_update(17.0, 12.5, 2.0, 3.0, 12500.0, 17.5, 2e-4, integ, iref);
  CHECK(integ < 1e-3);
  CHECK(std::abs(V) <= 17.5);
  V = current_loop_update(-17.0, 12.5, 0.0, 3.0, 12500.0, 17.5, 2e-4, integ, iref);
  CHECK(V >= -17.5);
}

namespace {
// RMS current and mean lift of a bench vehicle after settling, with hot or cold windings.
struct BenchResult { double i_rms, i_ref_rms, lift; };
BenchResult bench(DriveMode mode, double T_amb) {
  VehicleParams p = test_vehicle(1);
  p.T_amb = T_amb;  // windings start (and stay near) T_amb: R = R0 (1 + alpha (T - T0))
  Engine e({p}, 2e-4);
  Drive& d = e.drive(0);
  d.mode = mode;
  for (int m = 0; m < 2; ++m) { d.vpp[m] = 1.2; d.vb[m] = 2.5; d.freq[m] = 22.0; }
  e.step(2500, 1);
  e.reset_accumulators();
  double sr = 0, n = 0;
  for (int k = 0; k < 2273; ++k) {  // 10 strokes at 22 Hz, sampled every substep
    e.step(1, 1);
    sr += e.cl_i_ref[0] * e.cl_i_ref[0];
    n += 1;
  }
  const double T = e.acc_time[0];
  return {std::sqrt(e.acc_current_sq[0] / T), std::sqrt(sr / n), e.acc_lc_force[2] / T};
}
}  // namespace

TEST_CASE("current loop: tracks V_cmd/R0 and holds current and lift when the windings are hot") {
  const BenchResult ol_cold = bench(DriveMode::Sine, 25.0), ol_hot = bench(DriveMode::Sine, 85.0);
  const BenchResult cl_cold = bench(DriveMode::CurrentLoop, 25.0), cl_hot = bench(DriveMode::CurrentLoop, 85.0);
  // R rises by alpha * 60 K = 20 %: open-loop current and lift fall
  CHECK(ol_hot.i_rms < 0.9 * ol_cold.i_rms);
  CHECK(ol_hot.lift < 0.9 * ol_cold.lift);
  // the loop makes the current follow the set point (within a few %) whatever the resistance
  CHECK(cl_cold.i_rms == doctest::Approx(cl_cold.i_ref_rms).epsilon(0.05));
  CHECK(cl_hot.i_rms == doctest::Approx(cl_hot.i_ref_rms).epsilon(0.05));
  CHECK(cl_hot.i_rms == doctest::Approx(cl_cold.i_rms).epsilon(0.02));
  CHECK(cl_hot.lift == doctest::Approx(cl_cold.lift).epsilon(0.02));
}

TEST_CASE("current loop: controller state is per motor, reset with the vehicle, off in other modes") {
  VehicleParams p = test_vehicle(1);
  Engine e({p, p}, 2e-4);
  for (int i = 0; i < 2; ++i) {
    Drive& d = e.drive(i);
    d.mode = i == 0 ? DriveMode::CurrentLoop : DriveMode::Sine;
    for (int m = 0; m < 2; ++m) { d.vpp[m] = 1.0; d.vb[m] = 2.5; d.freq[m] = 22.0; }
  }
  e.step(300, 1);
  CHECK(std::abs(e.cl_integral[0]) + std::abs(e.cl_integral[1]) > 0);
  CHECK(e.cl_integral[2] == 0.0);
  CHECK(e.cl_integral[3] == 0.0);
  CHECK(e.cl_voltage[0] == doctest::Approx(e.voltage[0]));  // the held voltage reaches the motor
  const double o[3] = {0, 0, 0};
  e.reset_vehicle(0, o);
  CHECK(e.cl_integral[0] == 0.0);
  CHECK(e.cl_voltage[0] == 0.0);
}
