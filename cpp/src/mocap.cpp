#include "fwmav/mocap.hpp"

#include "fwmav/quaternion.hpp"

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace fwmav {

void noisy_euler(int n, const double* quat, const double* rot, double* euler) {
#ifdef _OPENMP
  const int nt = omp_get_max_threads();   // all the CPUs, or OMP_NUM_THREADS (1 in the sharded env's workers)
#else
  const int nt = 1;
#endif
  // rows are independent: the same numbers on any thread count; threads from ~2000 rows (a period's
  // frames of a vectorised env's copies), below that waking the team costs more than it saves
#pragma omp parallel for num_threads(nt) schedule(static) if (nt > 1 && n >= 2000)
  for (int i = 0; i < n; ++i) {
    const double* q = quat + 4 * i;
    const double* r = rot + 3 * i;
    double dq[4], qn[4];
    rotation_quat(r, 0.5, 0.5, dq);   // the noise rotation (sensing._small_rotation_quat)
    quat_mul(q, dq, qn);
    const double w = qn[0], x = qn[1], y = qn[2], z = qn[3];
    double* e = euler + 3 * i;
    e[0] = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
    e[1] = std::asin(std::min(std::max(2 * (w * y - z * x), -1.0), 1.0));
    e[2] = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  }
  (void)nt;
}

}  // namespace fwmav
