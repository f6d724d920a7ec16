// A self-contained test vehicle (no Python): rectangular-ish wing, thesis-like actuator.
#pragma once
#include "fwmav/params.hpp"

inline fwmav::VehicleParams test_vehicle(int mode = 1) {
  fwmav::VehicleParams p;
  p.mode = mode;
  p.body_mass = 2.9e-3;
  p.body_inertia = {1.5e-6, 4.5e-7, 1.13e-6, 0, 0, 0};
  p.hinge = {0.0, 0.004, 0.01};
  p.n_strips = 10;
  for (int j = 0; j < p.n_strips; ++j) {
    p.strip_r.push_back(0.035 + 0.007 * (j + 0.5));
    p.strip_chord.push_back(0.0205);
    p.strip_dr.push_back(0.007);
  }
  p.wing_mass = 1.2e-4;
  p.wing_com = {0.07, 0.008, 0.0};
  p.wing_inertia = {4e-9, 4.9e-8, 5.3e-8, 0, 0, 0};
  p.hub_inertia = 6e-8;
  p.pitch_inertia = 1.2e-8;
  p.b_m = {6e-6, 6e-6};
  p.effects.on[fwmav::effect::winding_temp_coeff] = 1;
  p.effects.p0[fwmav::effect::winding_temp_coeff] = 3.42e-3;
  return p;
}
