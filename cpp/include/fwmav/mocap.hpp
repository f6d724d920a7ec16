// The motion-capture frames' attitude (python/fwmav_swarm/control/sensing.py, Sensors.sample_frames):
// the true attitude rotated by a small noise rotation, as Z-Y-X Euler angles (eq. 6.4). The NumPy
// twin is sensing._noisy_euler_numpy (tests/test_control_units.py checks the two agree).
#pragma once

namespace fwmav {

// n rows: quat (n, 4) w, x, y, z (body to world), rot (n, 3) [rad] rotation vectors of the noise,
// applied in the body frame (q * dq); euler (n, 3) [rad] roll, pitch, yaw out. Row-major.
void noisy_euler(int n, const double* quat, const double* rot, double* euler);

}  // namespace fwmav
