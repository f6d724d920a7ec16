// Two-node thermal model of one motor (thesis sec. 3.6, Table 3.5, eq. 3.3-3.5).
#pragma once
#include "fwmav/params.hpp"

namespace fwmav {

// Winding resistance at winding temperature T_w (eq. 3.4 when the effect is on).
double winding_resistance(const VehicleParams& p, double T_w);

// Temperature rates of windings and case [K/s] for current I [A] and effective speed [rpm].
void thermal_rates(const VehicleParams& p, double current, double speed_rpm, double T_w,
                   double T_c, double& dT_w, double& dT_c);

// Integrates the thermal model alone at a constant RMS current and speed (RK4, step dt) until the
// case reaches T_stop or t_end passes. Returns the time the case reached T_stop, or -1.
double thermal_time_to_case_temp(const VehicleParams& p, double current_rms, double speed_rpm,
                                 double T_stop, double t_end, double dt);

}  // namespace fwmav
