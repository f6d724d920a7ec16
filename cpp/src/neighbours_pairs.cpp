// close_pairs, nearest_useful_distance, flowers_at and the observation rows (neighbours.hpp). Compiled with -ffp-contract=off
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

#include <algorithm>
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

namespace fwmav {

void flowers_at(int n_rows, const double* pos, const std::uint8_t* mask, const double* flower_pos, const double* radius,
                const std::int64_t* fbase, int count, const std::int64_t* x_order, const double* x_sorted, double cut,
                double hover, double vertical_tolerance, std::int64_t* at) {
  for (int r = 0; r < n_rows; ++r) {
    at[r] = -1;
    const double* q = pos + 3 * static_cast<std::size_t>(r);
    if ((mask && !mask[r]) || !std::isfinite(q[0]) || !std::isfinite(q[1])) continue;
    const std::int64_t s = fbase[r];
    const double* f = flower_pos + 3 * static_cast<std::size_t>(s);
    const double* xs = x_sorted + s;
    const std::int64_t* order = x_order + s;
    int best = -1;
    double best_d2 = INFINITY;
    // a flower whose zone holds the vehicle is within its radius <= cut horizontally, so within cut in x
    for (int i = static_cast<int>(std::lower_bound(xs, xs + count, q[0] - cut) - xs); i < count && xs[i] <= q[0] + cut; ++i) {
      const int j = static_cast<int>(order[i]);
      const double dx = f[3 * j] - q[0], dy = f[3 * j + 1] - q[1];
      double d2 = dx * dx;
      d2 += dy * dy;
      d2 += 0.0;                                   // the z term of the (x, y, 0) rows NumPy sums
      if (!(d2 < best_d2 || (d2 == best_d2 && j < best))) continue;
      if (!(std::sqrt(d2) <= radius[s + j])) continue;
      if (!(std::abs(q[2] - (f[3 * j + 2] + hover)) <= vertical_tolerance)) continue;
      best = j;
      best_d2 = d2;
    }
    at[r] = best;
  }
}

void flower_rows(int n_rows, int k, int slots, int S, const std::int64_t* idx, const std::int64_t* fbase,
                 const double* visit_points, const double* pos, const std::uint8_t* pollinated, const double* pollen,
                 const double* capacity, const std::uint8_t* useful, const std::int64_t* species, double* out) {
  const int width = 7 + S;
  for (int r = 0; r < n_rows; ++r) {
    const double* p = pos + 3 * static_cast<std::size_t>(r);
    for (int c = 0; c < k; ++c) {
      const std::size_t rc = static_cast<std::size_t>(r) * k + c;
      const std::int64_t g = fbase[r] + idx[rc];
      const double* v = visit_points + 3 * static_cast<std::size_t>(g);
      double* o = out + (static_cast<std::size_t>(r) * slots + c) * width;
      o[0] = v[0] - p[0];
      o[1] = v[1] - p[1];
      o[2] = v[2] - p[2];
      o[3] = 1.0;
      o[4] = pollinated[g] ? 1.0 : 0.0;
      o[5] = pollen[g] / std::max(capacity[g], 1e-9);
      o[6] = useful[rc] ? 1.0 : 0.0;
      for (int s = 0; s < S; ++s) o[7 + s] = species[g] == s ? 1.0 : 0.0;
    }
  }
}

void neighbour_rows(int n_rows, int k, int slots, const std::int64_t* nb, const std::int64_t* start, const double* pos,
                    const double* vel, double* out) {
  for (int r = 0; r < n_rows; ++r) {
    for (int c = 0; c < k; ++c) {
      const std::int64_t j = nb[static_cast<std::size_t>(r) * k + c];
      if (j < 0) continue;
      const std::size_t g = static_cast<std::size_t>(start[r] + j);
      double* o = out + (static_cast<std::size_t>(r) * slots + c) * 7;
      for (int i = 0; i < 3; ++i) {
        o[i] = pos[3 * g + i] - pos[3 * static_cast<std::size_t>(r) + i];
        o[3 + i] = vel[3 * g + i] - vel[3 * static_cast<std::size_t>(r) + i];
      }
      o[6] = 1.0;
    }
  }
}

}  // namespace fwmav
