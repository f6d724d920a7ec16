#include "fwmav/turbulence.hpp"

#include <vector>

#include "fwmav/pack.hpp"

namespace fwmav {

void turbulence(int n_fields, const std::int64_t* rows, int M, const double* pos, const double* t,
                const double* steady, const double* k, const double* a, const double* w, const double* phase,
                const double* t_scale, double* out) {
  using T = Pack<kLanes>;
  constexpr int L = kLanes;
  const int MP = (M + L - 1) / L * L;   // modes padded to whole packs (padding: a = 0)
  // per field, the modes as structure of arrays: kx, ky, kz, ax, ay, az, w t + phi
  std::vector<double> soa(7 * static_cast<std::size_t>(MP));
  std::size_t r0 = 0;
  for (int e = 0; e < n_fields; ++e) {
    std::fill(soa.begin(), soa.end(), 0.0);
    const double te = t[e];
    for (int m = 0; m < M; ++m) {
      const std::size_t em = static_cast<std::size_t>(e) * M + m;
      for (int j = 0; j < 3; ++j) {
        soa[j * MP + m] = k[3 * em + j];
        soa[(3 + j) * MP + m] = a[3 * em + j];
      }
      soa[6 * MP + m] = w[em] * te + phase[em];
    }
    const double U[3] = {steady[3 * e], steady[3 * e + 1], steady[3 * e + 2]};
    for (std::int64_t r = 0; r < rows[e]; ++r, ++r0) {
      const double* p = pos + 3 * r0;
      const T q0(p[0] - U[0] * te), q1(p[1] - U[1] * te), q2(p[2] - U[2] * te);
      T s0(0.0), s1(0.0), s2(0.0);
      for (int m = 0; m < MP; m += L) {
        T kx, ky, kz, ax, ay, az, c0;
        for (int l = 0; l < L; ++l) {
          kx.set(l, soa[0 * MP + m + l]); ky.set(l, soa[1 * MP + m + l]); kz.set(l, soa[2 * MP + m + l]);
          ax.set(l, soa[3 * MP + m + l]); ay.set(l, soa[4 * MP + m + l]); az.set(l, soa[5 * MP + m + l]);
          c0.set(l, soa[6 * MP + m + l]);
        }
        T sn, cs;
        sincos(q0 * kx + q1 * ky + q2 * kz + c0, sn, cs);
        s0 += ax * cs;
        s1 += ay * cs;
        s2 += az * cs;
      }
      double u[3] = {0.0, 0.0, 0.0};
      for (int l = 0; l < L; ++l) {
        u[0] += s0[l];
        u[1] += s1[l];
        u[2] += s2[l];
      }
      for (int j = 0; j < 3; ++j) out[3 * r0 + j] = t_scale[e] * u[j];
    }
  }
}

}  // namespace fwmav
