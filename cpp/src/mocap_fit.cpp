// SensorBank's fit (mocap.hpp, mocap_fit). Compiled with -ffp-contract=off (CMakeLists.txt): every
// product and sum is rounded on its own, as NumPy rounds it.
#include <cmath>
#include <vector>

#include "fwmav/mocap.hpp"

namespace fwmav {
namespace {

// NumPy's pairwise summation of a contiguous array (numpy/_core/src/umath/loops_utils.h.src,
// pairwise_sum), which np.sum and np.mean use along the last axis: in order below 8 terms, then eight
// running sums, then halves.
double numpy_sum(const double* a, int n) {
  if (n < 8) {
    double res = 0.;
    for (int i = 0; i < n; ++i) res += a[i];
    return res;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    int i = 8;
    for (; i < n - (n % 8); i += 8)
      for (int j = 0; j < 8; ++j) r[j] += a[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  int n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_sum(a, n2) + numpy_sum(a + n2, n - n2);
}

}  // namespace

void mocap_fit(int E, int N, int K, const double* times, const std::int64_t* count, const double* pos,
               const double* eul, const double* t, double latency, double fit_window, double keep, double* p0,
               double* vp, double* e0, double* ve, double* t_new, std::uint8_t* valid) {
  std::vector<double> S(K), ts(K), d2(K), w(K);
  std::vector<int> slot(K);
  const std::size_t block = static_cast<std::size_t>(N) * 3;                 // one copy's rows of one slot
  const auto frame = [&](const double* a, int s, int e) { return a + (static_cast<std::size_t>(s) * E + e) * block; };
  for (int e = 0; e < E; ++e) {
    // the copy's frames, oldest first
    for (int c = 0; c < K; ++c) {
      const std::int64_t serial = count[e] - K + c;
      slot[c] = serial >= 0 ? static_cast<int>(serial % K) : 0;
      S[c] = serial >= 0 ? times[static_cast<std::size_t>(e) * K + slot[c]] : -INFINITY;
    }
    // delivered: kept (not older than the newest frame minus keep) and taken latency before t; one run
    const double kept_from = S[K - 1] - keep, deliver_to = t[e] - latency + 1e-9;
    int first_d = -1, last_d = -1;
    for (int c = 0; c < K; ++c) {
      if (S[c] > -INFINITY && S[c] >= kept_from && S[c] <= deliver_to) {
        if (first_d < 0) first_d = c;
        last_d = c;
      }
    }
    const int nD = first_d < 0 ? 0 : last_d - first_d + 1;
    double* P0 = p0 + e * block;
    double* VP = vp + e * block;
    double* E0 = e0 + e * block;
    double* VE = ve + e * block;
    if (nD < 2) {   // Sensors.read's invalid measurement: the newest delivered frame as is
      valid[e] = 0;
      t_new[e] = nD ? S[last_d] : -INFINITY;
      for (std::size_t r = 0; r < block; ++r) {
        P0[r] = nD ? frame(pos, slot[last_d], e)[r] : 0.0;
        E0[r] = nD ? frame(eul, slot[last_d], e)[r] : 0.0;
        VP[r] = VE[r] = 0.0;
      }
      continue;
    }
    valid[e] = 1;
    const double tn = t_new[e] = S[last_d];
    // the fit: the delivered frames in the window (at least the last two)
    const double win_from = tn - fit_window - 1e-9;
    int f0 = last_d + 1;
    for (int c = first_d; c <= last_d; ++c)
      if (S[c] >= win_from) { f0 = c; break; }
    if (last_d - f0 + 1 < 2) f0 = last_d - 1;
    const int nF = last_d - f0 + 1;
    for (int i = 0; i < nF; ++i) ts[i] = S[f0 + i] - tn;
    const double tm = numpy_sum(ts.data(), nF) / nF;
    for (int i = 0; i < nF; ++i) d2[i] = (ts[i] - tm) * (ts[i] - tm);
    const double den = numpy_sum(d2.data(), nF);
    for (int i = 0; i < nF; ++i) w[i] = (ts[i] - tm) / den;
    // einsum("k,knj->nj", w, P) and P.mean(0): frame by frame in time order
    for (std::size_t r = 0; r < block; ++r) {
      const double* P = frame(pos, slot[f0], e);
      const double* A = frame(eul, slot[f0], e);
      double svp = w[0] * P[r], sve = w[0] * A[r], sp = P[r], se = A[r];
      for (int i = 1; i < nF; ++i) {
        const double pr = frame(pos, slot[f0 + i], e)[r], ar = frame(eul, slot[f0 + i], e)[r];
        svp = svp + w[i] * pr;
        sve = sve + w[i] * ar;
        sp = sp + pr;
        se = se + ar;
      }
      VP[r] = svp;
      VE[r] = sve;
      P0[r] = sp / nF - svp * tm;
      E0[r] = se / nF - sve * tm;
    }
  }
}

}  // namespace fwmav
