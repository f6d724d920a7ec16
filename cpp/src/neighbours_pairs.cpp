// close_pairs (neighbours.hpp). Compiled with -ffp-contract=off (CMakeLists.txt): the squared
// distances round as scipy's k-d tree rounds them.
#include "fwmav/neighbours.hpp"

namespace fwmav {

std::vector<std::int64_t> close_pairs(int n, const double* points, const std::int64_t* group, double r2) {
  std::vector<std::int64_t> out;
  for (int a = 0; a < n; ++a) {
    const double* p = points + 3 * static_cast<std::size_t>(a);
    for (int b = a + 1; b < n && group[b] == group[a]; ++b) {
      const double* q = points + 3 * static_cast<std::size_t>(b);
      const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
      double d2 = dx * dx;
      d2 += dy * dy;
      d2 += dz * dz;
      if (d2 <= r2) {
        out.push_back(a);
        out.push_back(b);
      }
    }
  }
  return out;
}

}  // namespace fwmav
