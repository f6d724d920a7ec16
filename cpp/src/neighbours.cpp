#include "fwmav/neighbours.hpp"

#include <algorithm>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace fwmav {

namespace {

struct Cand {
  double d2;    // [m^2]
  int j;
};

// Adds candidate (d2, j) to the list top[0..n) of at most `want` entries ordered by (d2, j); the
// candidates arrive in ascending j, so a later one goes after the equal distances already there.
inline void offer(Cand* top, int& n, int want, double d2, int j) {
  if (n == want) {
    if (!(d2 < top[n - 1].d2)) return;   // the common case once the list is full: one comparison
    --n;
  }
  int m = n++;
  while (m > 0 && d2 < top[m - 1].d2) {
    top[m] = top[m - 1];
    --m;
  }
  top[m] = Cand{d2, j};
}

}  // namespace

void nearest_in_groups(int n_rows, const double* query, const double* points, const std::int64_t* start, int count,
                       const std::int64_t* self, const std::uint8_t* point_ok, const std::uint8_t* prefer,
                       const std::int64_t* limit, int k, std::int64_t* idx) {
#ifdef _OPENMP
  const int nt = omp_get_max_threads();   // all the CPUs, or OMP_NUM_THREADS (1 in the sharded env's workers)
#else
  const int nt = 1;
#endif
  // rows are independent (each its own buffers): a row's result does not depend on the thread count;
  // below ~40 000 pairs waking the thread team costs more than it saves
  const bool parallel = nt > 1 && static_cast<long>(n_rows) * count >= 40000;
#pragma omp parallel num_threads(nt) if (parallel)
  {
    std::vector<Cand> top(static_cast<std::size_t>(std::max(k, 1)));
    std::vector<double> d2(static_cast<std::size_t>(std::max(count, 1)));
    std::vector<std::uint8_t> use(static_cast<std::size_t>(std::max(count, 1)));
#pragma omp for schedule(static)
    for (int r = 0; r < n_rows; ++r) {
      const double* q = query + 3 * static_cast<std::size_t>(r);
      const std::int64_t s = start[r];
      const int want = std::max(0, std::min(k, limit ? static_cast<int>(limit[r]) : k));
      int n = 0;
      if (want) {
        // the squared distances of the whole group first (a loop the compiler vectorises), then the
        // selection, which after the first few candidates is one comparison per point
        const double* p = points + 3 * static_cast<std::size_t>(s);
        for (int j = 0; j < count; ++j) {
          const double dx = p[3 * j] - q[0], dy = p[3 * j + 1] - q[1], dz = p[3 * j + 2] - q[2];
          d2[j] = dx * dx + dy * dy + dz * dz;
        }
        for (int j = 0; j < count; ++j) use[j] = point_ok ? point_ok[s + j] != 0 : 1;
        if (self && self[r] >= 0 && self[r] < count) use[self[r]] = 0;
        const std::uint8_t* pref = prefer ? prefer + static_cast<std::size_t>(r) * count : nullptr;
        // the preferred candidates (every candidate without a preference) by (d2, j), then the others
        // by (d2, j) in the places left: the order (preferred first, d2, j)
        for (int j = 0; j < count; ++j)
          if (use[j] && (!pref || pref[j])) offer(top.data(), n, want, d2[j], j);
        if (pref && n < want) {
          int m = 0;
          Cand* rest = top.data() + n;
          for (int j = 0; j < count; ++j)
            if (use[j] && !pref[j]) offer(rest, m, want - n, d2[j], j);
          n += m;
        }
      }
      std::int64_t* out = idx + static_cast<std::size_t>(r) * k;
      for (int m = 0; m < k; ++m) out[m] = m < n ? top[static_cast<std::size_t>(m)].j : -1;
    }
  }
  (void)nt;
}

}  // namespace fwmav

namespace fwmav {

void useful_flowers(int n_rows, int K, int S, const std::int64_t* idx, const std::int64_t* fbase, const double* load,
                    const std::uint8_t* load_mixed, const std::int64_t* load_source, const std::uint8_t* latched,
                    const std::int64_t* dwell_flower, const std::uint8_t* room, const std::int64_t* species,
                    const std::uint8_t* pollinated, const double* pollen, std::uint8_t* out) {
  for (int r = 0; r < n_rows; ++r) {
    const double* L = load + static_cast<std::size_t>(r) * S;
    const std::uint8_t* Mx = load_mixed + static_cast<std::size_t>(r) * S;
    const std::int64_t* Src = load_source + static_cast<std::size_t>(r) * S;
    std::uint8_t* o = out + static_cast<std::size_t>(r) * K;
    for (int c = 0; c < K; ++c) {
      const std::int64_t fi = idx ? idx[static_cast<std::size_t>(r) * K + c] : c;
      const std::int64_t fg = fbase[r] + fi;
      const std::int64_t s = species[fg];
      const bool carried = L[s] > 1e-12;
      const bool foreign = carried && (Mx[s] || Src[s] != fi);
      const bool pick = L[s] <= 1e-12 && pollen[fg] > 1e-12 && room[r];
      const bool here = latched[r] && dwell_flower[r] == fi;
      o[c] = !pollinated[fg] && !here && (foreign || pick);
    }
  }
}

}  // namespace fwmav
