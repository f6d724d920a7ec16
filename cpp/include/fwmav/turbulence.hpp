// The wind's turbulence (python/fwmav_swarm/pollination/wind.py): a sum of M random Fourier modes
// advected with the steady wind, u(p, t) = t_scale sum_m a_m cos(k_m . (p - U t) + w_m t + phi_m).
// The NumPy twin is wind._turbulence_numpy (tests/test_wind.py checks the two agree).
#pragma once

#include <cstdint>

namespace fwmav {

// n_fields fields with M modes each; field e covers rows[e] consecutive rows of pos (R, 3) [m] and
// out (R, 3) [m/s], at time t[e] [s], with steady wind steady (E, 3) [m/s], wave vectors k (E, M, 3)
// [1/m], directions a (E, M, 3) (unit), angular frequencies w (E, M) [rad/s], phases phase (E, M)
// [rad] and amplitude t_scale (E,) [m/s]. Each row is summed over the modes in a fixed order (SIMD
// lanes over modes, then the lanes), so a row's value does not depend on the other rows.
void turbulence(int n_fields, const std::int64_t* rows, int M, const double* pos, const double* t,
                const double* steady, const double* k, const double* a, const double* w, const double* phase,
                const double* t_scale, double* out);

}  // namespace fwmav
