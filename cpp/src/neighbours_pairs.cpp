// close_pairs and nearest_useful_distance (neighbours.hpp). Compiled with -ffp-contract=off
// (CMakeLists.txt): the squared distances round as scipy's k-d tree and NumPy round them.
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

#include <cmath>

namespace fwmav {

void nearest_useful_distance(int n_rows, const double* pos, const double* points, const std::int64_t* fbase,
                             int count, const std::uint8_t* useful, double* out) {
  for (int r = 0; r < n_rows; ++r) {
    const double* p = pos + 3 * static_cast<std::size_t>(r);
    const double* f = points + 3 * static_cast<std::size_t>(fbase[r]);
    const std::uint8_t* u = useful + static_cast<std::size_t>(r) * count;
    double best = INFINITY;
    bool nan = false;
    for (int j = 0; j < count; ++j) {
      if (!u[j]) continue;
      const double dx = p[0] - f[3 * j], dy = p[1] - f[3 * j + 1], dz = p[2] - f[3 * j + 2];
      double d2 = dx * dx;
      d2 += dy * dy;
      d2 += dz * dz;
      if (std::isnan(d2)) nan = true;
      else if (d2 < best) best = d2;
    }
    out[r] = (nan || std::isinf(best)) ? NAN : std::sqrt(best);
  }
}

}  // namespace fwmav
