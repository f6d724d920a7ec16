#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "fwmav/dynamics.hpp"
#include "fwmav/engine.hpp"
#include "test_vehicle.hpp"

using namespace fwmav;

TEST_CASE("prescribed kinematics: rates are the derivatives of the angles") {
  VehicleParams p = test_vehicle(2);
  const double h = 1e-6;
  for (double t : {0.001, 0.013, 0.02, 0.037}) {
    double a[3], b[3], c[3], d[3];
    prescribed_kinematics(p, t - h, a, b);
    prescribed_kinematics(p, t + h, c, d);
    double th[3], ph[3];
    prescribed_kinematics(p, t, th, ph);
    CHECK(th[1] == doctest::Approx((c[0] - a[0]) / (2 * h)).epsilon(1e-6));
    CHECK(th[2] == doctest::Approx((c[1] - a[1]) / (2 * h)).epsilon(1e-6));
    CHECK(ph[1] == doctest::Approx((d[0] - b[0]) / (2 * h)).epsilon(1e-6));
    CHECK(ph[2] == doctest::Approx((d[1] - b[1]) / (2 * h)).epsilon(1e-5));
    CHECK(std::abs(ph[0]) <= p.pk_phi_amp + 1e-15);
  }
}

static Engine conservative_engine(int mode, double dt) {
  VehicleParams p = test_vehicle(mode);
  p.aero_on = 0; p.b_w = 0; p.b_m = {0, 0}; p.stoppers_on = 0; p.motor_connected = 0; p.gravity_on = 0;
  Engine e({p}, dt);
  e.theta[0] = 0.5; e.theta[1] = -0.3; e.phi[0] = 0.2; e.phi[1] = 0.4;
  if (mode == 0) { e.omega[0] = 0.5; e.omega[1] = -1.0; e.vel[2] = 0.2; }
  return e;
}

TEST_CASE("energy is conserved with aero, damping, stoppers and motor off") {
  for (int mode : {0, 1}) {
    Engine e = conservative_engine(mode, 1e-4);
    const double E0 = e.energy(0);
    double err = 0;
    for (int k = 0; k < 40; ++k) {
      e.step(100, 1);
      err = std::max(err, std::abs(e.energy(0) - E0) / E0);
    }
    CAPTURE(mode);
    CHECK(err < 1e-5);
  }
}

TEST_CASE("stepping is identical on 1 and 2 threads") {
  std::vector<VehicleParams> ps;
  for (int i = 0; i < 6; ++i) {
    VehicleParams p = test_vehicle(i % 2);
    p.K_s = 0.018 * (1.0 + 0.05 * i);
    ps.push_back(p);
  }
  Engine a(ps, 2e-4), b(ps, 2e-4);
  for (Engine* e : {&a, &b})
    for (int i = 0; i < 6; ++i) {
      e->pos[3 * i + 2] = 1.0;
      e->drive(i).vpp[0] = e->drive(i).vpp[1] = 2.0 + 0.1 * i;
    }
  a.step(600, 1);  // 6 x 600 vehicle-substeps: above the engine's threshold for using threads
  b.step(600, 2);
  CHECK(a.theta == b.theta);
  CHECK(a.pos == b.pos);
  CHECK(a.T_w == b.T_w);
}

TEST_CASE("mirror-symmetric drive gives no side force or roll torque on the load cell") {
  Engine e({test_vehicle(1)}, 2e-4);
  e.drive(0).vpp[0] = e.drive(0).vpp[1] = 2.2;
  e.drive(0).freq[0] = e.drive(0).freq[1] = 22.0;
  e.step(2000, 1);
  e.reset_accumulators();
  e.step(1000, 1);
  const double Fz = e.acc_lc_force[2] / e.acc_time[0];
  CHECK(Fz > 0.01);
  CHECK(std::abs(e.acc_lc_force[1]) < 1e-12);
  CHECK(std::abs(e.acc_lc_torque[0]) < 1e-12);
}

TEST_CASE("a diverging vehicle is flagged and frozen, the others go on") {
  VehicleParams bad = test_vehicle(1);
  bad.k_stop = 1e4;  // far too stiff for this step
  Engine e({bad, test_vehicle(1)}, 2e-4);
  for (int i = 0; i < 2; ++i) e.drive(i).vpp[0] = e.drive(i).vpp[1] = 2.4;
  e.step(3000, 1);
  CHECK((e.events[0] & kEvDiverged) != 0);
  CHECK(e.active[0] == 0);
  CHECK(e.active[1] == 1);
  CHECK(std::isfinite(e.phi_dot[0]));
  CHECK(e.time[1] > e.time[0]);
}

TEST_CASE("invalid parameters are rejected") {
  VehicleParams p = test_vehicle(1);
  p.strip_dr.pop_back();
  CHECK_THROWS_AS(Engine({p}, 2e-4), std::invalid_argument);
  CHECK_THROWS_AS(Engine({test_vehicle(1)}, 0.5), std::invalid_argument);
  CHECK_THROWS_AS(Engine(std::vector<VehicleParams>{}, 1e-4), std::invalid_argument);
}
