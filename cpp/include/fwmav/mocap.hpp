// The motion-capture frames' attitude (python/fwmav_swarm/control/sensing.py, Sensors.sample_frames):
// the true attitude rotated by a small noise rotation, as Z-Y-X Euler angles (eq. 6.4). The NumPy
// twin is sensing._noisy_euler_numpy (tests/test_control_units.py checks the two agree).
#pragma once

#include <cstdint>

namespace fwmav {

// n rows: quat (n, 4) w, x, y, z (body to world), rot (n, 3) [rad] rotation vectors of the noise,
// applied in the body frame (q * dq); euler (n, 3) [rad] roll, pitch, yaw out. Row-major.
void noisy_euler(int n, const double* quat, const double* rot, double* euler);

}  // namespace fwmav

namespace fwmav {

// The estimator's fit of many scenario copies at once (python/fwmav_swarm/control/sensor_bank.py,
// SensorBank.read): each copy's delivered frames (taken at least `latency` before its time t[e] and
// kept: not older than its newest frame minus `keep`), fitted over `fit_window` (at least the last
// two) by a straight line per coordinate, evaluated at the newest delivered frame. The same
// operations in the same order as Sensors.read's NumPy code (python/fwmav_swarm/control/sensing.py),
// so the numbers are the same bit for bit: NumPy's pairwise sums for the time weights, the frames
// summed in time order, and no fused multiply-adds (mocap_fit.cpp is compiled with
// -ffp-contract=off). tests/test_sensor_bank.py compares the two.
//   times (E, K): each copy's frame times by ring slot [s] (-inf: none); count (E,): frames each copy
//   stored ever (copy e's oldest-first order is serials count - K .. count - 1, slot = serial mod K);
//   pos, eul (K, E, N, 3) by slot; t (E,) [s].
// Out: p0, vp, e0, ve (E N, 3): fitted position, velocity, attitude and attitude rate; t_new (E,): the
// newest delivered frame's time (-inf: none); valid (E,): at least two delivered. A copy with fewer
// gets its newest delivered frame as p0, e0 (zeros without one) and zero rates.
void mocap_fit(int E, int N, int K, const double* times, const std::int64_t* count, const double* pos,
               const double* eul, const double* t, double latency, double fit_window, double keep, double* p0,
               double* vp, double* e0, double* ve, double* t_new, std::uint8_t* valid);

}  // namespace fwmav
