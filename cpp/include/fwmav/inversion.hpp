// The controller's wrench inversion (thesis sec. 6.2; python/fwmav_swarm/control/calibration.py,
// Calibration.invert): per agent, the commands x = (V_pp,L, V_pp,R, V_b) at which the calibrated
// quadratic surfaces of the two wings give the requested (F_z, tau_x, tau_y), by Newton's method
// projected onto the command box after every step. Python keeps the NumPy twin
// (Calibration.invert(..., reference=True)); tests/test_calibration.py checks the two agree.
#pragma once

namespace fwmav {

// n agents in consecutive groups of group_size (the copies of a vectorised env; group_size <= 0 or
// >= n: one group). coef (n, 2 wings, 3 quantities, 6 basis terms [1, a, b, a^2, a b, b^2] with
// a = V_pp, b = V_b - 2.5), target (n, 3), lo and hi (n, 3) the command box, x (n, 3) the start on
// entry and the commands on return, all row-major. At most `iterations` steps; a group stops after
// the step in which none of its agents moved more than 1e-13 V, so a group gets exactly what
// inverting it alone gives. The driver's input range (V_b +- V_pp / 2 inside 0..5 V) is applied to
// V_b after each step. A (near) singular Jacobian gets the pseudo-inverse step.
void invert_wrench(int n, const double* coef, const double* target, const double* lo, const double* hi, double* x,
                   int iterations, int group_size);

}  // namespace fwmav
