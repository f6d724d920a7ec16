#include "fwmav/thermal.hpp"

#include "fwmav/thermal_lanes.hpp"

namespace fwmav {

using P1 = Pack<1>;

namespace {
LaneParams<P1> one_lane(const VehicleParams& p) {
  LaneParams<P1> lp;
  lp.set_lane(0, p);
  return lp;
}
}  // namespace

double winding_resistance(const VehicleParams& p, double T_w) {
  return winding_resistance_lanes(one_lane(p), P1(T_w))[0];
}

void thermal_rates(const VehicleParams& p, double current, double speed_rpm, double T_w,
                   double T_c, double& dT_w, double& dT_c) {
  P1 a, b;
  thermal_rates_lanes(one_lane(p), P1(current), P1(speed_rpm), P1(T_w), P1(T_c), a, b);
  dT_w = a[0];
  dT_c = b[0];
}

double thermal_time_to_case_temp(const VehicleParams& p, double current_rms, double speed_rpm,
                                 double T_stop, double t_end, double dt) {
  const LaneParams<P1> lp = one_lane(p);
  auto rates = [&](double Tw, double Tc, double& a, double& b) {
    P1 pa, pb;
    thermal_rates_lanes(lp, P1(current_rms), P1(speed_rpm), P1(Tw), P1(Tc), pa, pb);
    a = pa[0];
    b = pb[0];
  };
  double Tw = p.T_amb, Tc = p.T_amb, t = 0.0;
  while (t < t_end) {
    double a1, b1, a2, b2, a3, b3, a4, b4;
    rates(Tw, Tc, a1, b1);
    rates(Tw + 0.5 * dt * a1, Tc + 0.5 * dt * b1, a2, b2);
    rates(Tw + 0.5 * dt * a2, Tc + 0.5 * dt * b2, a3, b3);
    rates(Tw + dt * a3, Tc + dt * b3, a4, b4);
    const double Tc_new = Tc + dt / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4);
    Tw += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
    if (Tc_new >= T_stop) return t + dt * (T_stop - Tc) / (Tc_new - Tc);  // linear in the last step
    Tc = Tc_new;
    t += dt;
  }
  return -1.0;
}

}  // namespace fwmav
