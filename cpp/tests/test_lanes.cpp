// The lane instantiations of the equations of motion: one lane and kLanes lanes give bitwise the same
// derivative and the same trajectories, also with different vehicles in one lane group.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "fwmav/engine.hpp"
#include "fwmav/lanes.hpp"
#include "test_vehicle.hpp"

using namespace fwmav;

namespace {
// A state away from rest, different per vehicle index v.
void test_state(int v, double* x) {
  for (int j = 0; j < sx::kN; ++j) x[j] = 0.0;
  x[sx::kPos + 2] = 1.0 + 0.01 * v;
  const double q[4] = {0.99, 0.05 + 0.01 * v, -0.07, 0.1};
  const double nq = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (int j = 0; j < 4; ++j) x[sx::kQuat + j] = q[j] / nq;
  for (int j = 0; j < 3; ++j) { x[sx::kVel + j] = 0.3 * (j + 1) - 0.05 * v; x[sx::kOmega + j] = 2.0 - j + 0.1 * v; }
  for (int m = 0; m < 2; ++m) {
    x[sx::kTheta + m] = 0.5 - 0.3 * m + 0.02 * v;
    x[sx::kPhi + m] = 0.6 - 0.9 * m;
    x[sx::kThetaDot + m] = 80.0 - 170.0 * m + v;
    x[sx::kPhiDot + m] = -300.0 + 500.0 * m;
    x[sx::kTw + m] = 40.0 + m;
    x[sx::kTc + m] = 35.0 + 2.0 * m;
    x[sx::kOmegaEff + m] = 3000.0;
    x[sx::kDrivePhase + m] = 1.0 + m;
  }
}
}  // namespace

TEST_CASE("derivative: one lane and kLanes lanes give the same bits") {
  using TW = Pack<kLanes>;
  std::vector<VehicleParams> ps;
  for (int l = 0; l < kLanes; ++l) {
    VehicleParams p = test_vehicle(l % 3 == 0 ? 0 : (l % 3 == 1 ? 1 : 2));
    p.K_w *= 1.0 + 0.1 * l;
    if (l == 2) p.wing_model = {1, 0};
    if (l == 3) { p.effects.on[effect::twist_lift_factor] = 1; p.effects.p0[effect::twist_lift_factor] = 0.6; p.effects.p1[effect::twist_lift_factor] = 2.0; }
    if (l == 4) { p.effects.on[effect::wake_capture] = 1; p.effects.p0[effect::wake_capture] = 0.3; p.effects.p1[effect::wake_capture] = 0.1; }
    if (l == 5) { p.n_strips = 6; p.strip_r.resize(6); p.strip_chord.resize(6); p.strip_dr.resize(6); }
    if (l == 6) { p.effects.on[effect::stroke_plane_compliance] = 1; p.effects.p0[effect::stroke_plane_compliance] = 200; p.effects.p1[effect::stroke_plane_compliance] = 0.1; }
    ps.push_back(p);
  }
  LaneParams<TW> lp;
  LaneDrive<TW> ld;
  TW X[sx::kN], DX[sx::kN], t, tr[2];
  for (int l = 0; l < kLanes; ++l) {
    lp.set_lane(l, ps[l]);
    Drive d;
    d.vpp[0] = d.vpp[1] = 2.0 + 0.1 * l;
    if (l == 1) { d.mode = DriveMode::Volts; d.v_raw[0] = 3.0; d.v_raw[1] = -2.0; }
    ld.set_lane(l, d);
    double x[sx::kN];
    test_state(l, x);
    for (int j = 0; j < sx::kN; ++j) X[j].set(l, x[j]);
    t.set(l, 0.01 * l);
    tr[0].set(l, -0.001); tr[1].set(l, -0.002);
  }
  prepare_lanes(lp);
  LaneOutputs<TW> lo;
  derivative_lanes(lp, ld, t, X, tr, DX, lo);
  for (int l = 0; l < kLanes; ++l) {
    Drive d;
    d.vpp[0] = d.vpp[1] = 2.0 + 0.1 * l;
    if (l == 1) { d.mode = DriveMode::Volts; d.v_raw[0] = 3.0; d.v_raw[1] = -2.0; }
    double x[sx::kN], dx[sx::kN];
    test_state(l, x);
    const double trl[2] = {-0.001, -0.002};
    Outputs o;
    derivative(ps[l], d, 0.01 * l, x, trl, dx, o);
    for (int j = 0; j < sx::kN; ++j) {
      CAPTURE(l);
      CAPTURE(j);
      CAPTURE(dx[j]);
      CAPTURE(DX[j][l]);
      const double dxw = DX[j][l];
      CHECK(std::memcmp(&dx[j], &dxw, sizeof(double)) == 0);
    }
    CHECK(o.p_aero == lo.p_aero[l]);
    CHECK(o.current[0] == lo.current[0][l]);
    CHECK(o.lc_force[2] == lo.lc_force[2][l]);
  }
}

TEST_CASE("vectorised sin, cos and atan2 agree with libm to a few ulp") {
  using TW = Pack<kLanes>;
  double worst_s = 0, worst_a = 0;
  for (int k = 0; k < 200000; ++k) {
    const double a = -2000.0 + 0.02 * k + 1e-7 * (k % 7);
    TW s, c;
    sincos(TW(a), s, c);
    worst_s = std::max({worst_s, std::abs(s[0] - std::sin(a)), std::abs(c[kLanes - 1] - std::cos(a))});
    Pack<1> s1, c1;
    sincos(Pack<1>(a), s1, c1);
    CHECK(s1[0] == s[0]);
    CHECK(c1[0] == c[0]);
    const double y = std::abs(std::sin(0.37 * k)), x = std::abs(std::cos(0.11 * k)) + 1e-9 * (k % 3);
    const double at = atan2_pos(TW(y), TW(x))[0];
    worst_a = std::max(worst_a, std::abs(at - std::atan2(y, x)));
    CHECK(atan2_pos(Pack<1>(y), Pack<1>(x))[0] == at);
  }
  CHECK(worst_s < 1e-15);
  CHECK(worst_a < 1e-15);
  MESSAGE("max |sincos - libm| = " << worst_s << ", max |atan2 - libm| = " << worst_a);
}
