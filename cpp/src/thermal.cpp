#include "fwmav/thermal.hpp"

#include <algorithm>

namespace fwmav {

double winding_resistance(const VehicleParams& p, double T_w) {
  if (p.effects.on[effect::winding_temp_coeff]) return p.R0 * (1.0 + p.effects.p0[effect::winding_temp_coeff] * (T_w - p.T0));
  return p.R0;
}

void thermal_rates(const VehicleParams& p, double current, double speed_rpm, double T_w,
                   double T_c, double& dT_w, double& dT_c) {
  const double joule = current * current * winding_resistance(p, T_w);
  double R12 = p.R12_0;
  if (p.effects.on[effect::speed_dependent_convection]) R12 -= p.effects.p0[effect::speed_dependent_convection] * speed_rpm;
  R12 = std::max(R12, p.R12_min);
  const double bushing =
      p.effects.on[effect::bushing_friction_heat] ? p.effects.p0[effect::bushing_friction_heat] * speed_rpm : 0.0;
  const double R_case = p.heatsink ? p.R4 * p.R_fin / (p.R4 + p.R_fin) : p.R4;
  const double C23 = p.heatsink ? p.C23_heatsink : p.C23;
  const double q12 = (T_w - T_c) / R12;
  dT_w = (joule - q12) / p.C1;
  dT_c = (q12 + bushing - (T_c - p.T_amb) / R_case) / C23;
}

double thermal_time_to_case_temp(const VehicleParams& p, double current_rms, double speed_rpm,
                                 double T_stop, double t_end, double dt) {
  double Tw = p.T_amb, Tc = p.T_amb, t = 0.0;
  while (t < t_end) {
    double a1, b1, a2, b2, a3, b3, a4, b4;
    thermal_rates(p, current_rms, speed_rpm, Tw, Tc, a1, b1);
    thermal_rates(p, current_rms, speed_rpm, Tw + 0.5 * dt * a1, Tc + 0.5 * dt * b1, a2, b2);
    thermal_rates(p, current_rms, speed_rpm, Tw + 0.5 * dt * a2, Tc + 0.5 * dt * b2, a3, b3);
    thermal_rates(p, current_rms, speed_rpm, Tw + dt * a3, Tc + dt * b3, a4, b4);
    const double Tc_new = Tc + dt / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4);
    Tw += dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
    if (Tc_new >= T_stop) return t + dt * (T_stop - Tc) / (Tc_new - Tc);  // linear in the last step
    Tc = Tc_new;
    t += dt;
  }
  return -1.0;
}

}  // namespace fwmav
