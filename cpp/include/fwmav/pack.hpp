// Lanes across vehicles: Pack<W> holds one double per vehicle of a lane group of W vehicles.
//
// The equations of motion (cpp/src/dynamics_impl.hpp) are written once, as templates over a lane
// type T, and instantiated for Pack<1> (one vehicle) and Pack<kLanes> (kLanes vehicles at once).
// Every operation on a Pack is element-wise: lane l of the result depends on lane l of the
// operands only, so a vehicle's trajectory does not depend on its neighbours or on W. Branches on
// per-vehicle data become masks (PMask<W>) and select(); transcendental functions are evaluated
// lane by lane with the same libm call the one-lane instantiation makes, so that Pack<1> and
// Pack<W> give bitwise the same numbers. Pack<1> is a two-element vector, not a scalar: the core is
// compiled with -ffp-contract=fast (fused multiply-adds, CMakeLists.txt), and GCC contracts
// a * b + c alike in vector code of any width but differently in scalar code.
//
// GCC/Clang vector extensions: with AVX-512 a Pack<8> is one zmm register; without -march=native
// (FWMAV_NATIVE=OFF) the compiler lowers the same code to SSE2.
#pragma once
#include <cmath>
#include <cstdint>

// Eigen's AVX-512 code trips GCC 12's -Wmaybe-uninitialized inside the compiler's intrinsics headers
// (see cpp/src/dynamics.cpp): silenced for Eigen's headers only, wherever they are included first.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Core>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace fwmav {

#if defined(__AVX512F__)
constexpr int kLanes = 8;
#else
constexpr int kLanes = 4;
#endif

// GCC vector types per width (a vector_size attribute with a template-dependent size is dropped).
template <int W> struct VecTypes;
#define FWMAV_VEC_TYPES(W)                                                    \
  template <> struct VecTypes<W> {                                            \
    typedef double D __attribute__((vector_size(8 * W)));                     \
    typedef std::int64_t I __attribute__((vector_size(8 * W)));               \
  };
// One lane: a two-element vector whose second element repeats the first. The one-lane code then
// goes through the compiler as vector code, like every other width, so that its contraction of
// a * b + c into fused multiply-adds is decided alike (CMakeLists.txt); two-element vectors are
// SSE registers, as cheap per operation as scalars. (GCC 12 at -O3 miscompiled one-element vector
// types: the aerodynamic loop's masks came out false.)
template <> struct VecTypes<1> {
  typedef double D __attribute__((vector_size(16)));
  typedef std::int64_t I __attribute__((vector_size(16)));
};
FWMAV_VEC_TYPES(2)
FWMAV_VEC_TYPES(4)
FWMAV_VEC_TYPES(8)
#undef FWMAV_VEC_TYPES

template <int W>
struct PMask {
  using V = typename VecTypes<W>::I;
  V m;
  PMask() = default;
  struct Raw {};
  PMask(Raw, V x) : m(x) {}
  PMask(bool b) { m = V{} + (b ? std::int64_t(-1) : std::int64_t(0)); }
  friend PMask operator&&(PMask a, PMask b) { return PMask(Raw{}, a.m & b.m); }
  friend PMask operator||(PMask a, PMask b) { return PMask(Raw{}, a.m | b.m); }
  friend PMask operator!(PMask a) { return PMask(Raw{}, ~a.m); }
  friend PMask operator!=(PMask a, PMask b) { return PMask(Raw{}, a.m ^ b.m); }  // exclusive or
  bool operator[](int l) const { return m[l] != 0; }
  void set(int l, bool b) {  // as Pack::set: one lane writes both elements
    const std::int64_t e = b ? -1 : 0;
    if constexpr (W == 1) m = V{} + e; else m[l] = e;
  }
};

// The lanes' sign bits in one integer (bit l = lane l; a mask lane is all ones or all zeros): one
// instruction instead of a lane-by-lane extraction (any() guards every optional term of the
// derivative).
template <int W>
inline unsigned sign_bits(PMask<W> a) {
#if defined(__AVX512F__)
  if constexpr (W == 8) return _mm512_test_epi64_mask((__m512i)a.m, (__m512i)a.m);
#endif
#if defined(__AVX__)
  if constexpr (W == 4) return (unsigned)_mm256_movemask_pd((__m256d)a.m);
#endif
#if defined(__SSE2__)
  if constexpr (W == 2) return (unsigned)_mm_movemask_pd((__m128d)a.m);
  if constexpr (W == 1) return (unsigned)_mm_movemask_pd((__m128d)a.m) & 1u;
#endif
  unsigned b = 0;
  for (int l = 0; l < W; ++l) b |= (a.m[l] != 0 ? 1u : 0u) << l;
  return b;
}
template <int W>
inline bool any(PMask<W> a) { return sign_bits(a) != 0u; }
template <int W>
inline bool all(PMask<W> a) { return sign_bits(a) == (W >= 32 ? ~0u : (1u << W) - 1u); }

template <int W>
struct Pack {
  using V = typename VecTypes<W>::D;
  using Mask = PMask<W>;
  static constexpr int width = W;
  V v;
  Pack() = default;
  Pack(double d) { v = V{} + d; }  // NOLINT: broadcast, implicit like a double
  struct Raw {};
  Pack(Raw, V x) : v(x) {}  // from the vector itself
  double operator[](int l) const { return v[l]; }
  void set(int l, double d) {
    if constexpr (W == 1) v = V{} + d; else v[l] = d;  // one lane: both elements
  }

  friend Pack operator+(Pack a, Pack b) { return Pack(Raw{}, a.v + b.v); }
  friend Pack operator-(Pack a, Pack b) { return Pack(Raw{}, a.v - b.v); }
  friend Pack operator*(Pack a, Pack b) { return Pack(Raw{}, a.v * b.v); }
  friend Pack operator/(Pack a, Pack b) { return Pack(Raw{}, a.v / b.v); }
  friend Pack operator-(Pack a) { return Pack(Raw{}, -a.v); }
  Pack& operator+=(Pack b) { v += b.v; return *this; }
  Pack& operator-=(Pack b) { v -= b.v; return *this; }
  Pack& operator*=(Pack b) { v *= b.v; return *this; }
  Pack& operator/=(Pack b) { v /= b.v; return *this; }
  // (vector comparisons give -1 / 0 per element: the mask itself)
  friend Mask operator<(Pack a, Pack b) { return Mask(typename Mask::Raw{}, a.v < b.v); }
  friend Mask operator<=(Pack a, Pack b) { return Mask(typename Mask::Raw{}, a.v <= b.v); }
  friend Mask operator>(Pack a, Pack b) { return Mask(typename Mask::Raw{}, a.v > b.v); }
  friend Mask operator>=(Pack a, Pack b) { return Mask(typename Mask::Raw{}, a.v >= b.v); }
  friend Mask operator==(Pack a, Pack b) { return Mask(typename Mask::Raw{}, a.v == b.v); }
  friend Mask operator!=(Pack a, Pack b) { return Mask(typename Mask::Raw{}, a.v != b.v); }
};

// select(m, a, b): a where m, b elsewhere.
template <int W>
inline Pack<W> select(PMask<W> m, Pack<W> a, Pack<W> b) {
  return Pack<W>(typename Pack<W>::Raw{}, m.m ? a.v : b.v);
}
template <int W>
inline PMask<W> select(PMask<W> m, PMask<W> a, PMask<W> b) {
  return PMask<W>(typename PMask<W>::Raw{}, (m.m & a.m) | (~m.m & b.m));
}

template <int W>
inline Pack<W> abs(Pack<W> a) {
  // clear the sign bit, as std::abs does (abs(-0.0) = +0.0)
  using IV = typename VecTypes<W>::I;
  using DV = typename VecTypes<W>::D;
  return Pack<W>(typename Pack<W>::Raw{}, (DV)((IV)a.v & (IV{} + INT64_MAX)));  // vector casts keep the bits
}
template <int W>
inline Pack<W> sqrt(Pack<W> a) {  // IEEE sqrt is correctly rounded: same bits in scalar and vector code
#if defined(__AVX512F__)
  // (the masked forms with an all-ones mask: _mm512_sqrt_pd's undefined pass-through operand trips
  // GCC 12's -Wuninitialized; the same instruction)
  if constexpr (W == 8) return Pack<W>(typename Pack<W>::Raw{}, (typename Pack<W>::V)_mm512_mask_sqrt_pd((__m512d)a.v, 0xFF, (__m512d)a.v));
#endif
#if defined(__AVX__)
  if constexpr (W == 4) return Pack<W>(typename Pack<W>::Raw{}, (typename Pack<W>::V)_mm256_sqrt_pd((__m256d)a.v));
#endif
#if defined(__SSE2__)
  if constexpr (W <= 2) return Pack<W>(typename Pack<W>::Raw{}, (typename Pack<W>::V)_mm_sqrt_pd((__m128d)a.v));
#endif
  Pack<W> r;
  for (int l = 0; l < W; ++l) r.set(l, __builtin_sqrt(a[l]));
  return r;
}
template <int W>
inline Pack<W> max(Pack<W> a, Pack<W> b) { return select(a < b, b, a); }
template <int W>
inline Pack<W> min(Pack<W> a, Pack<W> b) { return select(b < a, b, a); }
template <int W>
inline Pack<W> clamp(Pack<W> x, Pack<W> lo, Pack<W> hi) { return min(max(x, lo), hi); }
template <int W>
inline Pack<W> sign(Pack<W> x) { return select(x > Pack<W>(0.0), Pack<W>(1.0), Pack<W>(-1.0)); }

// Lane-by-lane libm calls (bitwise those of the one-lane instantiation).
#define FWMAV_PACK_UNARY(fn)                                    \
  template <int W>                                              \
  inline Pack<W> fn(Pack<W> a) {                                \
    Pack<W> r;                                                  \
    for (int l = 0; l < W; ++l) r.set(l, std::fn(a[l]));        \
    return r;                                                   \
  }
FWMAV_PACK_UNARY(sin)
FWMAV_PACK_UNARY(cos)
FWMAV_PACK_UNARY(exp)
FWMAV_PACK_UNARY(log)
FWMAV_PACK_UNARY(tanh)
#undef FWMAV_PACK_UNARY
template <int W>
inline Pack<W> atan2(Pack<W> y, Pack<W> x) {
  Pack<W> r;
  for (int l = 0; l < W; ++l) r.set(l, std::atan2(y[l], x[l]));
  return r;
}


// ---- Vectorised sin/cos and atan2 (the Cephes algorithms, S. L. Moshier): the libm calls above
// are lane-by-lane scalar code and were the largest single cost of a lane group (a perf profile in
// docs/performance.md). Same polynomials in every lane width, so Pack<1> and Pack<W> still agree
// bitwise; against libm they differ by an ulp or two (the accuracy test in benchmarks/ and tests/
// decides whether that matters: it does not, docs/performance.md).
// Rounding toward zero and toward -infinity, lane by lane (vroundpd: AVX2 has no packed
// double -> int64 conversion, which GCC would emulate lane by lane through general registers).
enum class Rounding { TowardZero, Down };
template <Rounding R, int W>
inline Pack<W> round_to(Pack<W> a) {
  using V = typename Pack<W>::V;
#if defined(__SSE4_1__) || defined(__AVX__) || defined(__AVX512F__)
  constexpr int mode = (R == Rounding::TowardZero ? _MM_FROUND_TO_ZERO : _MM_FROUND_TO_NEG_INF) | _MM_FROUND_NO_EXC;
#endif
#if defined(__AVX512F__)
  if constexpr (W == 8) return Pack<W>(typename Pack<W>::Raw{}, (V)_mm512_mask_roundscale_pd((__m512d)a.v, 0xFF, (__m512d)a.v, mode));  // (as sqrt)
#endif
#if defined(__AVX__)
  if constexpr (W == 4) return Pack<W>(typename Pack<W>::Raw{}, (V)_mm256_round_pd((__m256d)a.v, mode));
#endif
#if defined(__SSE4_1__)
  if constexpr (W <= 2) return Pack<W>(typename Pack<W>::Raw{}, (V)_mm_round_pd((__m128d)a.v, mode));
#endif
  Pack<W> r;
  for (int l = 0; l < W; ++l) r.set(l, R == Rounding::TowardZero ? std::trunc(a[l]) : std::floor(a[l]));
  return r;
}
template <int W>
inline Pack<W> trunc(Pack<W> a) { return round_to<Rounding::TowardZero>(a); }
template <int W>
inline Pack<W> floor(Pack<W> a) { return round_to<Rounding::Down>(a); }

// sin and cos of a (|a| up to ~1e8: Cody-Waite reduction by pi/4 in three parts, as Cephes sin.c).
template <int W>
inline void sincos(Pack<W> a, Pack<W>& s, Pack<W>& c) {
  using T = Pack<W>;
  constexpr double DP1 = 7.85398125648498535156E-1, DP2 = 3.77489470793079817668E-8,
                   DP3 = 2.69515142907905952645E-15, FOPI = 1.27323954473516268615;  // 4/pi
  const PMask<W> neg = a < T(0.0);
  const T x = abs(a);
  // the octant, in doubles (exact: integers below 2^53): y = j + (j & 1) for j = trunc(x 4 / pi),
  // and e = y mod 8 in {0, 2, 4, 6}
  const T tj = trunc(x * FOPI);
  const T y = tj + (tj - 2.0 * floor(tj * 0.5));
  const T e = y - 8.0 * floor(y * 0.125);
  const T z = ((x - y * DP1) - y * DP2) - y * DP3;
  const T zz = z * z;
  const T ps = z + z * zz * (((((1.58962301576546568060E-10 * zz - 2.50507477628578072866E-8) * zz + 2.75573136213857245213E-6) * zz -
                                1.98412698295895385996E-4) * zz + 8.33333333332211858878E-3) * zz - 1.66666666666666307295E-1);
  const T pc = 1.0 - 0.5 * zz + zz * zz * (((((-1.13585365213876817300E-11 * zz + 2.08757008419747316778E-9) * zz - 2.75573141792967388112E-7) * zz +
                                              2.48015872888517045348E-5) * zz - 1.38888888888730564116E-3) * zz + 4.16666666666665929218E-2);
  // octant j in {0, 2, 4, 6}: sin = ps, pc, -ps, -pc; cos = pc, -ps, -pc, ps
  const PMask<W> j2 = (e == T(2.0)) || (e == T(6.0));
  const PMask<W> j4 = e >= T(4.0);
  T sv = select(j2, pc, ps), cv = select(j2, -ps, pc);
  sv = select(j4, -sv, sv);
  cv = select(j4, -cv, cv);
  s = select(neg, -sv, sv);
  c = cv;
}

// atan2(y, x) for y >= 0, x >= 0 (the angle of attack of a strip), in [0, pi/2] (Cephes atan.c on
// t = y / x, with its reductions at tan(3 pi / 8) and 0.66; one division for the reduced argument).
template <int W>
inline Pack<W> atan2_pos(Pack<W> y, Pack<W> x) {
  using T = Pack<W>;
  constexpr double T3P8 = 2.41421356237309504880, MOREBITS = 6.123233995736765886130E-17;
  constexpr double PIO2 = 1.57079632679489661923, PIO4 = 0.78539816339744830962;
  // u = -1/t, (t - 1)/(t + 1) or t, with t = y / x, as one division
  const PMask<W> big = y > T3P8 * x, mid = !big && y > 0.66 * x;
  const T u = select(big, -x, select(mid, y - x, y)) / select(big, y, select(mid, y + x, x));
  const T base = select(big, T(PIO2), select(mid, T(PIO4), T(0.0)));
  const T z = u * u;
  const T P = (((-8.750608600031904122785E-1 * z - 1.615753718733365076637E1) * z - 7.500855792314704667340E1) * z -
               1.228866684490136173410E2) * z - 6.485021904942025371773E1;
  const T Q = ((((z + 2.485846490142306297962E1) * z + 1.650270098316988542046E2) * z + 4.328810604912902668951E2) * z +
               4.853903996359136964868E2) * z + 1.945506571482613964425E2;
  T r = u * (z * P / Q) + u;
  r = r + select(big, T(MOREBITS), select(mid, T(0.5 * MOREBITS), T(0.0)));
  return base + r;
}
}  // namespace fwmav

// Eigen matrices over Pack: fixed-size expressions with a custom scalar (as for autodiff types);
// Eigen does not vectorise them itself, each Pack operation is the SIMD operation.
namespace Eigen {
template <int W>
struct NumTraits<fwmav::Pack<W>> : GenericNumTraits<double> {
  typedef fwmav::Pack<W> Real;
  typedef fwmav::Pack<W> NonInteger;
  typedef fwmav::Pack<W> Nested;
  typedef fwmav::Pack<W> Literal;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 0, ReadCost = 1, AddCost = 1, MulCost = 1 };
};
template <int W, typename Op>
struct ScalarBinaryOpTraits<fwmav::Pack<W>, double, Op> { typedef fwmav::Pack<W> ReturnType; };
template <int W, typename Op>
struct ScalarBinaryOpTraits<double, fwmav::Pack<W>, Op> { typedef fwmav::Pack<W> ReturnType; };
}  // namespace Eigen
