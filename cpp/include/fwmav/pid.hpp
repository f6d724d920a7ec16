// The PID loops of the controller (python/fwmav_swarm/control/pid.py, Controller.update), for many agents
// at once: position and velocity errors rotated into the heading frame (the measured yaw), the world-frame
// horizontal integrator, desired tilt, the attitude PIDs to torques and the altitude PID to the thrust,
// with the tilt compensation. The same operations in the same order as the NumPy code (Controller._loops_numpy,
// its twin; tests/test_control_units.py), compiled without fused multiply-adds (CMakeLists.txt), and
// clipping as np.clip clips (NaN stays NaN), so the results are NumPy's bit for bit where the C library's
// sin and cos are NumPy's.
#pragma once

namespace fwmav {

// The gains, one row of n per gain in this order (Controller's Gains fields by these names).
constexpr int kPidGains = 21;
constexpr const char* kPidGainNames[kPidGains] = {
    "roll_p", "roll_i", "roll_d", "pitch_p", "pitch_i", "pitch_d", "z_p", "z_i", "z_d", "fwd_p", "fwd_i",
    "fwd_d", "lat_p", "lat_i", "lat_d", "max_tilt", "max_torque", "max_z_acc", "i_limit_att", "i_limit_z",
    "i_limit_xy"};

// Per agent i of n: setpoint, sp_vel, pos, vel, euler (roll, pitch, yaw), euler_rate (3 per agent),
// att_offset (2: roll, pitch), dt [s], mass [kg], gains (kPidGains x n). int_xy (2), int_att (2), int_z (1)
// are updated in place; out: F_z [N], tau_x, tau_y [N m]. G: gravity [m/s^2] (the controller's, pid.py).
void pid_loops(int n, const double* setpoint, const double* sp_vel, const double* pos, const double* vel,
               const double* euler, const double* euler_rate, const double* att_offset, const double* dt,
               const double* mass, const double* gains, double* int_xy, double* int_att, double* int_z, double* F_z,
               double* tau_x, double* tau_y, double G);

}  // namespace fwmav
