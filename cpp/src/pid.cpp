// pid_loops (pid.hpp). Compiled with -ffp-contract=off (CMakeLists.txt): every product rounded before
// it is added, as NumPy evaluates the expressions.
#include "fwmav/pid.hpp"

#include <cmath>

namespace fwmav {

namespace {

// np.clip for doubles: NaN stays NaN, then max with lo (a > b ? a : b), then min with hi (a < b ? a : b)
inline double clip(double x, double lo, double hi) {
  if (std::isnan(x)) return x;
  const double t = x > lo ? x : lo;
  return t < hi ? t : hi;
}

}  // namespace

void pid_loops(int n, const double* setpoint, const double* sp_vel, const double* pos, const double* vel,
               const double* euler, const double* euler_rate, const double* att_offset, const double* dt,
               const double* mass, const double* gains, double* int_xy, double* int_att, double* int_z, double* F_z,
               double* tau_x, double* tau_y, double G) {
  auto g = [&](int k, int i) { return gains[static_cast<long>(k) * n + i]; };
  enum { roll_p, roll_i, roll_d, pitch_p, pitch_i, pitch_d, z_p, z_i, z_d, fwd_p, fwd_i, fwd_d, lat_p, lat_i, lat_d,
         max_tilt, max_torque, max_z_acc, i_limit_att, i_limit_z, i_limit_xy };
  for (int i = 0; i < n; ++i) {
    const double* sp = setpoint + 3 * i;
    const double* sv = sp_vel + 3 * i;
    const double* p = pos + 3 * i;
    const double* v = vel + 3 * i;
    const double roll = euler[3 * i], pitch = euler[3 * i + 1], yaw = euler[3 * i + 2];
    const double droll = euler_rate[3 * i], dpitch = euler_rate[3 * i + 1];
    const double h = dt[i];
    // position / velocity loop -> desired horizontal acceleration (heading frame) -> tilt
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double ew0 = sp[0] - p[0], ew1 = sp[1] - p[1];
    const double evw0 = sv[0] - v[0], evw1 = sv[1] - v[1];
    const double eh0 = c * ew0 + s * ew1, eh1 = -s * ew0 + c * ew1;
    const double evh0 = c * evw0 + s * evw1, evh1 = -s * evw0 + c * evw1;
    const double di0 = g(fwd_i, i) * eh0 * h, di1 = g(lat_i, i) * eh1 * h;
    const double lim = g(i_limit_xy, i);
    const double I0 = clip(int_xy[2 * i] + (c * di0 - s * di1), -lim, lim);
    const double I1 = clip(int_xy[2 * i + 1] + (s * di0 + c * di1), -lim, lim);
    int_xy[2 * i] = I0;
    int_xy[2 * i + 1] = I1;
    const double ih0 = c * I0 + s * I1, ih1 = -s * I0 + c * I1;
    const double a_fwd = g(fwd_p, i) * eh0 + g(fwd_d, i) * evh0 + ih0;
    const double a_left = g(lat_p, i) * eh1 + g(lat_d, i) * evh1 + ih1;
    const double mt = g(max_tilt, i);
    const double pitch_des = clip(a_fwd / G, -mt, mt) + att_offset[2 * i + 1];   // +pitch tilts the thrust forward
    const double roll_des = clip(-a_left / G, -mt, mt) + att_offset[2 * i];      // +roll tilts it to the right
    // attitude PIDs -> torques
    const double er = roll_des - roll, ep = pitch_des - pitch;
    const double la = g(i_limit_att, i), mq = g(max_torque, i);
    const double ia0 = clip(int_att[2 * i] + g(roll_i, i) * er * h, -la, la);
    const double ia1 = clip(int_att[2 * i + 1] + g(pitch_i, i) * ep * h, -la, la);
    int_att[2 * i] = ia0;
    int_att[2 * i + 1] = ia1;
    tau_x[i] = clip(g(roll_p, i) * er - g(roll_d, i) * droll + ia0, -mq, mq);
    tau_y[i] = clip(g(pitch_p, i) * ep - g(pitch_d, i) * dpitch + ia1, -mq, mq);
    // altitude PID -> F_z (weight feed-forward, tilt compensation)
    const double ez = sp[2] - p[2], evz = sv[2] - v[2];
    const double lz = g(i_limit_z, i);
    const double iz = clip(int_z[i] + g(z_i, i) * ez * h, -lz, lz);
    int_z[i] = iz;
    const double m = mass[i], za = g(max_z_acc, i);
    const double fz_pid = clip(g(z_p, i) * ez + g(z_d, i) * evz, -m * za, m * za) + iz;
    const double tilt = clip(std::cos(roll) * std::cos(pitch), 0.7, 1.0);
    F_z[i] = (m * G + fz_pid) / tilt;
  }
}

}  // namespace fwmav
