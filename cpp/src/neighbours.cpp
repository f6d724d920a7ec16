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
  std::vector<Cand> c;
  c.reserve(static_cast<std::size_t>(count));
  for (int r = 0; r < n_rows; ++r) {
    const double* q = query + 3 * static_cast<std::size_t>(r);
    const std::int64_t s = start[r];
    c.clear();
    for (int j = 0; j < count; ++j) {
      if (self && j == self[r]) continue;
      if (point_ok && !point_ok[s + j]) continue;
      const double* p = points + 3 * static_cast<std::size_t>(s + j);
      const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
      c.push_back({prefer && prefer[static_cast<std::size_t>(r) * count + j] ? 0 : (prefer ? 1 : 0),
                   dx * dx + dy * dy + dz * dz, j});
    }
    const int want = std::max(0, std::min<int>({k, static_cast<int>(c.size()),
                                                limit ? static_cast<int>(limit[r]) : k}));
    std::partial_sort(c.begin(), c.begin() + want, c.end(), before);
    std::int64_t* out = idx + static_cast<std::size_t>(r) * k;
    for (int m = 0; m < k; ++m) out[m] = m < want ? c[static_cast<std::size_t>(m)].j : -1;
  }
}

}  // namespace fwmav
