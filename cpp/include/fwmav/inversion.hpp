// The controller's wrench inversion (thesis sec. 6.2; python/fwmav_swarm/control/calibration.py,
// Calibration.invert): per agent, the commands x = (V_pp,L, V_pp,R, V_b) at which the calibrated
// quadratic surfaces of the two wings give the requested (F_z, tau_x, tau_y), by Newton's method
// projected onto the command box after every step. Python keeps the NumPy twin
// (Calibration.invert(..., reference=True)); tests/test_calibration.py checks the two agree.
#pragma once

namespace fwmav {

// n agents in consecutive groups of group_size (the copies of a vectorised env; group_size <= 0 or
// >= n: one group), all arrays row-major:
//   coef (n, 2 wings, 3 quantities, 6 basis terms [1, a, b, a^2, a b, b^2], a = V_pp, b = V_b - 2.5),
//   target (n, 3) [N, N m, N m], points_vpp and points_vb (n, 2 wings, n_points) [V] the calibration
//   grid, whose range per wing is the calibrated box, widened by ext_vpp and ext_vb [V] (V_pp >= 0),
//   v_trim (n, 2) [V] the start (with V_b = 2.5).
// Returns x (n, 3) = (V_pp,L, V_pp,R, V_b), the surfaces' wrench there `achieved` (n, 3), and per agent
// `outside` (beyond the calibrated box) and `saturated` (pinned at the widened box while the request
// is missed by more than 1e-4 N or 1e-7 N m), as Calibration.invert documents them.
// At most `iterations` steps; a group stops after the step in which none of its agents moved more
// than 1e-13 V, so a group gets exactly what inverting it alone gives. The driver's input range
// (V_b +- V_pp / 2 inside 0..5 V) is applied to V_b after each step. A (near) singular Jacobian gets
// the pseudo-inverse step.
struct InversionOut {
  double* x;
  double* achieved;
  unsigned char* outside;
  unsigned char* saturated;
};
void invert_wrench(int n, const double* coef, const double* target, const double* points_vpp, const double* points_vb,
                   int n_points, double ext_vpp, double ext_vb, const double* v_trim, int iterations, int group_size,
                   const InversionOut& out);

}  // namespace fwmav
