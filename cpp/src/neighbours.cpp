#include "fwmav/neighbours.hpp"

#include <algorithm>
#include <vector>

namespace fwmav {

void nearest_in_groups(int n_rows, const double* query, const double* points, const std::int64_t* start, int count,
                       const std::int64_t* self, const std::uint8_t* point_ok, const std::uint8_t* prefer,
                       const std::int64_t* limit, int k, std::int64_t* idx) {
  struct Cand {
    int rank;     // 0 preferred, 1 not
    double d2;    // [m^2]
    int j;
  };
  const auto before = [](const Cand& a, const Cand& b) {
    if (a.rank != b.rank) return a.rank < b.rank;
    if (a.d2 != b.d2) return a.d2 < b.d2;
    return a.j < b.j;
  };
  std::vector<Cand> top(static_cast<std::size_t>(k) + 1);   // the best so far, in order (insertion: k is small)
  for (int r = 0; r < n_rows; ++r) {
    const double* q = query + 3 * static_cast<std::size_t>(r);
    const std::int64_t s = start[r];
    const int want = std::max(0, std::min(k, limit ? static_cast<int>(limit[r]) : k));
    int n = 0;
    for (int j = 0; want && j < count; ++j) {
      if (self && j == self[r]) continue;
      if (point_ok && !point_ok[s + j]) continue;
      const double* p = points + 3 * static_cast<std::size_t>(s + j);
      const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
      const Cand c{prefer && !prefer[static_cast<std::size_t>(r) * count + j] ? 1 : 0, dx * dx + dy * dy + dz * dz, j};
      if (n == want && !before(c, top[n - 1])) continue;
      int m = n < want ? n++ : n - 1;          // the slot it enters from; shift the worse ones down
      while (m > 0 && before(c, top[m - 1])) {
        top[m] = top[m - 1];
        --m;
      }
      top[m] = c;
    }
    std::int64_t* out = idx + static_cast<std::size_t>(r) * k;
    for (int m = 0; m < k; ++m) out[m] = m < n ? top[static_cast<std::size_t>(m)].j : -1;
  }
}

}  // namespace fwmav
