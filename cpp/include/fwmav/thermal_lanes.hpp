// Two-node thermal model of one motor (thesis sec. 3.6, Table 3.5, eq. 3.3-3.5), over a lane group
// (T = Pack<W>, lanes.hpp). thermal.hpp's scalar functions are this code at one lane.
#pragma once
#include "fwmav/lanes.hpp"

namespace fwmav {

// Winding resistance at winding temperature T_w (eq. 3.4 when the effect is on).
template <class T>
inline T winding_resistance_lanes(const LaneParams<T>& p, T T_w) {
  const auto on = p.effects.on[effect::winding_temp_coeff] != T(0.0);
  return select(on, p.R0 * (T(1.0) + p.effects.p0[effect::winding_temp_coeff] * (T_w - p.T0)), p.R0);
}

// Temperature rates of windings and case [K/s] for current I [A] and effective speed [rpm].
template <class T>
inline void thermal_rates_lanes(const LaneParams<T>& p, T current, T speed_rpm, T T_w, T T_c, T& dT_w, T& dT_c) {
  const T joule = current * current * winding_resistance_lanes(p, T_w);
  T R12 = p.R12_0;
  R12 = select(p.effects.on[effect::speed_dependent_convection] != T(0.0),
               R12 - p.effects.p0[effect::speed_dependent_convection] * speed_rpm, R12);
  R12 = max(R12, p.R12_min);
  const T bushing = select(p.effects.on[effect::bushing_friction_heat] != T(0.0),
                           p.effects.p0[effect::bushing_friction_heat] * speed_rpm, T(0.0));
  const auto hs = p.heatsink != T(0.0);
  const T R_case = select(hs, p.R4 * p.R_fin / (p.R4 + p.R_fin), p.R4);
  const T C23 = select(hs, p.C23_heatsink, p.C23);
  const T q12 = (T_w - T_c) / R12;
  dT_w = (joule - q12) / p.C1;
  dT_c = (q12 + bushing - (T_c - p.T_amb) / R_case) / C23;
}

}  // namespace fwmav
