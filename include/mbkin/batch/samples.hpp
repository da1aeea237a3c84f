#pragma once
/// \file
/// \brief Monte-Carlo input samples of a batch from a description: a seed, a count and one
///        distribution per input slot, drawn by the counter-based generator Philox4x32-10
///        (Salmon, Moraes, Dror, Shaw, "Parallel random numbers: as easy as 1, 2, 3", SC 2011).
///
/// Sample k of slot j depends only on (seed, k, j): the generator has no state, the counter is
/// (k, j) and the key is the seed. So the samples can be made wherever they are used, in any order,
/// in parallel: on the CPU by fillInputs() (then BatchSolver solves them as any BatchInputs), or on
/// the OpenCL device by opencl::DeviceBatchSolver::solve(const InputSamples&, ...), where only this
/// description crosses the bus.
///
/// One text for both: the generator and the transforms are written once, in the macro
/// MBKIN_DETAIL_SAMPLES_CODE below, in the subset of C that is C++ and OpenCL C alike (fixed-width
/// unsigned types by the names mbkin_u32 and mbkin_u64, C casts, fma/frexp/sqrt unqualified). The
/// C++ side expands the macro into inline functions; the OpenCL side takes its text, stringified
/// (samplesOpenCLSource()), after a prelude that defines the two type names. The two cannot drift.
///
/// What is equal: everything, bit for bit. Philox is integer arithmetic (32-bit words, a 64-bit
/// product), identical everywhere. A uniform sample on [a, b] is fma(b - a, x, a) with x = (the top
/// 53 of 64 random bits) * 2^-53, an exact conversion. A normal sample is Box-Muller's cosine branch,
/// mean + sd * sqrt(-2 log u1) cos(2 pi u2), with a log and a cos of the shared text (mbkin_log,
/// mbkin_cos2pi: exact reductions, then polynomials of fma), not the libraries' (OpenCL allows its
/// log and cos 3 and 4 ulp in double, so they differ from glibc's). Every operation is then an
/// integer one, an exact one, or one that C++ and OpenCL C both round correctly (+, -, *, /, sqrt,
/// fma), each multiply-add an explicit fma (and FP_CONTRACT OFF on the device): the same bits on
/// the CPU and on every conforming device. The price is accuracy: mbkin_log is within a few ulp,
/// mbkin_cos2pi within 2e-16 (tested against the libraries).

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "batch_solver.hpp"

/// The generator and the transforms, C++ and OpenCL C alike (see the file comment). No line
/// comments inside: the macro is one logical line.
#define MBKIN_DETAIL_SAMPLES_CODE                                                                        \
  /* Philox4x32-10 (Random123's philox4x32_R with R = 10): the counter c (4 words) is replaced by  */   \
  /* its image under the key (k0, k1); the key is bumped by the Weyl constants before rounds 2..10 */   \
  inline void mbkin_philox4x32_10(mbkin_u32* c, mbkin_u32 k0, mbkin_u32 k1) {                          \
    for (int r = 0; r < 10; ++r) {                                                                     \
      if (r > 0) {                                                                                     \
        k0 += 0x9E3779B9u;                                                                             \
        k1 += 0xBB67AE85u;                                                                             \
      }                                                                                                \
      const mbkin_u64 p0 = (mbkin_u64)0xD2511F53u * (mbkin_u64)c[0];                                   \
      const mbkin_u64 p1 = (mbkin_u64)0xCD9E8D57u * (mbkin_u64)c[2];                                   \
      const mbkin_u32 c1 = c[1], c3 = c[3];                                                            \
      c[0] = (mbkin_u32)(p1 >> 32) ^ c1 ^ k0;                                                          \
      c[1] = (mbkin_u32)p1;                                                                            \
      c[2] = (mbkin_u32)(p0 >> 32) ^ c3 ^ k1;                                                          \
      c[3] = (mbkin_u32)p0;                                                                            \
    }                                                                                                  \
  }                                                                                                    \
  /* the top 53 of the 64 bits (hi, lo) times 2^-53: exact, a multiple of 2^-53 in [0, 1) */            \
  inline double mbkin_unit53(mbkin_u32 hi, mbkin_u32 lo) {                                             \
    return (double)((((mbkin_u64)hi << 32) | (mbkin_u64)lo) >> 11) * 0x1p-53;                          \
  }                                                                                                    \
  /* log(u) for u in (0, 1]: u = m 2^e by frexp (exact), m in [sqrt(1/2), sqrt(2)) by an exact */       \
  /* doubling, log m = 2 atanh(s) with s = (m - 1) / (m + 1) by a polynomial in s^2 of fma, */          \
  /* e ln 2 in two parts: within a few ulp, and the same bits wherever fma, / are correctly rounded */  \
  inline double mbkin_log(double u) {                                                                   \
    int e;                                                                                              \
    double m = frexp(u, &e);                                                                            \
    if (m < 0x1.6a09e667f3bcdp-1) {                                                                     \
      m = m + m;                                                                                        \
      e = e - 1;                                                                                        \
    }                                                                                                   \
    const double s = (m - 1.0) / (m + 1.0);                                                             \
    const double z = s * s;                                                                             \
    double p = 0x1.642c8590b2164p-5;                                                                    \
    p = fma(p, z, 0x1.8618618618618p-5);                                                                \
    p = fma(p, z, 0x1.af286bca1af28p-5);                                                                \
    p = fma(p, z, 0x1.e1e1e1e1e1e1ep-5);                                                                \
    p = fma(p, z, 0x1.1111111111111p-4);                                                                \
    p = fma(p, z, 0x1.3b13b13b13b14p-4);                                                                \
    p = fma(p, z, 0x1.745d1745d1746p-4);                                                                \
    p = fma(p, z, 0x1.c71c71c71c71cp-4);                                                                \
    p = fma(p, z, 0x1.2492492492492p-3);                                                                \
    p = fma(p, z, 0x1.999999999999ap-3);                                                                \
    p = fma(p, z, 0x1.5555555555555p-2);                                                                \
    p = fma(p, z, 1.0);                                                                                 \
    return fma((double)e, 0x1.62e42fee00000p-1, fma((double)e, 0x1.a39ef35793c76p-33, (s + s) * p));    \
  }                                                                                                     \
  /* cos(2 pi n 2^-53) for n < 2^53: the octant o from n's top 3 bits, the rest an exact fraction r, */ \
  /* and +-cos or +-sin of pi/4 r (even octants) or pi/4 (1 - r) (odd ones) by Taylor polynomials */    \
  /* of fma on [0, pi/4]: within 1e-16 absolute, the same bits wherever fma is correctly rounded */     \
  inline double mbkin_cos2pi(mbkin_u64 n) {                                                             \
    const int o = (int)(n >> 50);                                                                       \
    const double r = (double)(n & ((((mbkin_u64)1) << 50) - 1)) * 0x1p-50;                              \
    const double y = 0x1.921fb54442d18p-1 * ((o & 1) ? 1.0 - r : r);                                    \
    const double z = y * y;                                                                             \
    double v;                                                                                           \
    if (o == 1 || o == 2 || o == 5 || o == 6) {                                                         \
      double p = 0x1.952c77030ad4ap-49;                                                                 \
      p = fma(p, z, -0x1.ae7f3e733b81fp-41);                                                            \
      p = fma(p, z, 0x1.6124613a86d09p-33);                                                             \
      p = fma(p, z, -0x1.ae64567f544e4p-26);                                                            \
      p = fma(p, z, 0x1.71de3a556c734p-19);                                                             \
      p = fma(p, z, -0x1.a01a01a01a01ap-13);                                                            \
      p = fma(p, z, 0x1.1111111111111p-7);                                                              \
      p = fma(p, z, -0x1.5555555555555p-3);                                                             \
      p = fma(p, z, 1.0);                                                                               \
      v = y * p;                                                                                        \
    } else {                                                                                            \
      double p = -0x1.6827863b97d97p-53;                                                                \
      p = fma(p, z, 0x1.ae7f3e733b81fp-45);                                                             \
      p = fma(p, z, -0x1.93974a8c07c9dp-37);                                                            \
      p = fma(p, z, 0x1.1eed8eff8d898p-29);                                                             \
      p = fma(p, z, -0x1.27e4fb7789f5cp-22);                                                            \
      p = fma(p, z, 0x1.a01a01a01a01ap-16);                                                             \
      p = fma(p, z, -0x1.6c16c16c16c17p-10);                                                            \
      p = fma(p, z, 0x1.5555555555555p-5);                                                              \
      p = fma(p, z, -0.5);                                                                              \
      p = fma(p, z, 1.0);                                                                               \
      v = p;                                                                                            \
    }                                                                                                   \
    return o >= 2 && o <= 5 ? -v : v;                                                                   \
  }                                                                                                     \
  /* sample k of slot j for the seed (seedLo, seedHi): counter (k low, k high, j, 0), key the seed;  */ \
  /* kind 0 uniform on [a, b], 1 normal of mean a and standard deviation b (Box-Muller, cosine)     */ \
  inline double mbkin_sample(mbkin_u32 seedLo, mbkin_u32 seedHi, mbkin_u64 k, mbkin_u32 j, int kind,    \
                             double a, double b) {                                                     \
    mbkin_u32 c[4];                                                                                    \
    c[0] = (mbkin_u32)k;                                                                               \
    c[1] = (mbkin_u32)(k >> 32);                                                                       \
    c[2] = j;                                                                                          \
    c[3] = 0u;                                                                                         \
    mbkin_philox4x32_10(c, seedLo, seedHi);                                                            \
    if (kind == 0) return fma(b - a, mbkin_unit53(c[0], c[1]), a);                                     \
    const double u1 = 1.0 - mbkin_unit53(c[0], c[1]);                                                  \
    const mbkin_u64 n2 = (((mbkin_u64)c[2] << 32) | (mbkin_u64)c[3]) >> 11;                            \
    return fma(b, sqrt(-2.0 * mbkin_log(u1)) * mbkin_cos2pi(n2), a);                                   \
  }

#define MBKIN_DETAIL_SAMPLES_STRING2(...) #__VA_ARGS__
#define MBKIN_DETAIL_SAMPLES_STRING(...) MBKIN_DETAIL_SAMPLES_STRING2(__VA_ARGS__)

namespace mbkin {

namespace detail {
namespace samples_code {
using mbkin_u32 = std::uint32_t;
using mbkin_u64 = std::uint64_t;
using std::fma;
using std::frexp;
using std::sqrt;
MBKIN_DETAIL_SAMPLES_CODE
}  // namespace samples_code
}  // namespace detail

/// \brief The generator's text as OpenCL C (the prelude with the type names, then
///        MBKIN_DETAIL_SAMPLES_CODE stringified): `mbkin_philox4x32_10`, `mbkin_unit53` and
///        `mbkin_sample`, the very functions that philox4x32_10() and sampleValue() run on the CPU.
inline const char* samplesOpenCLSource() {
  static const std::string text =
      std::string("#pragma OPENCL EXTENSION cl_khr_fp64 : enable\n#pragma OPENCL FP_CONTRACT OFF\n"
                  "typedef uint mbkin_u32;\ntypedef ulong mbkin_u64;\n") +
      MBKIN_DETAIL_SAMPLES_STRING(MBKIN_DETAIL_SAMPLES_CODE) + "\n";
  return text.c_str();
}

/// \brief Philox4x32-10 of the counter \p ctr under the key \p key (Random123's philox4x32(ctr, key)),
///        the image returned in \p ctr.
inline void philox4x32_10(std::uint32_t ctr[4], const std::uint32_t key[2]) {
  detail::samples_code::mbkin_philox4x32_10(ctr, key[0], key[1]);
}

/// \brief How an input slot's values are distributed.
struct SampleDistribution {
  /// \brief Uniform on [a, b], or normal with mean a and standard deviation b.
  enum class Kind : int { Uniform = 0, Normal = 1 };
  Kind kind = Kind::Uniform;  ///< the distribution
  double a = 0.0;             ///< uniform: the lower end; normal: the mean
  double b = 1.0;             ///< uniform: the upper end; normal: the standard deviation

  /// \brief Uniform on [lo, hi] (lo <= hi).
  static SampleDistribution uniform(double lo, double hi) { return {Kind::Uniform, lo, hi}; }
  /// \brief Normal with \p mean and standard deviation \p sd (sd >= 0).
  static SampleDistribution normal(double mean, double sd) { return {Kind::Normal, mean, sd}; }
};

/// \brief A Monte-Carlo batch of input-slot values as a description: \p count poses, pose k's slot j
///        drawn from \p slots[j] by Philox4x32-10 with key \p seed and counter (k, j). Rates and
///        second rates are zero.
struct InputSamples {
  std::uint64_t seed = 0;                 ///< the generator's key: another seed, other samples
  Eigen::Index count = 0;                 ///< N, the number of poses
  std::vector<SampleDistribution> slots;  ///< one distribution per input slot (m of them)

  /// \brief The number of poses N.
  Eigen::Index size() const { return count; }
  /// \brief The number of input slots m.
  int slotCount() const { return static_cast<int>(slots.size()); }
};

/// \brief What is wrong with \p s ("" when it is usable): a negative count, a non-finite parameter,
///        a uniform with a > b, a normal with a negative standard deviation, more than 2^31 slots.
inline std::string checkSamples(const InputSamples& s) {
  if (s.count < 0) return "InputSamples::count is negative";
  for (std::size_t j = 0; j < s.slots.size(); ++j) {
    const SampleDistribution& d = s.slots[j];
    const std::string which = "InputSamples::slots[" + std::to_string(j) + "]";
    if (!std::isfinite(d.a) || !std::isfinite(d.b)) return which + " has a non-finite parameter";
    if (d.kind == SampleDistribution::Kind::Uniform && !(d.a <= d.b))
      return which + " is uniform on [a, b] with a > b";
    if (d.kind == SampleDistribution::Kind::Normal && !(d.b >= 0.0))
      return which + " is normal with a negative standard deviation";
    if (d.kind != SampleDistribution::Kind::Uniform && d.kind != SampleDistribution::Kind::Normal)
      return which + " has an unknown kind";
  }
  return "";
}

/// \brief Sample \p k of slot \p j of \p s (a function of the seed, k and j alone).
inline double sampleValue(const InputSamples& s, Eigen::Index k, int j) {
  const SampleDistribution& d = s.slots[static_cast<std::size_t>(j)];
  return detail::samples_code::mbkin_sample(static_cast<std::uint32_t>(s.seed), static_cast<std::uint32_t>(s.seed >> 32),
                                            static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(j),
                                            static_cast<int>(d.kind), d.a, d.b);
}

/// \brief The samples of poses \p first .. first + count - 1 into \p out, m x count column by column
///        (pose by pose).
inline void fillSamples(const InputSamples& s, Eigen::Index first, Eigen::Index count, double* out) {
  const int m = s.slotCount();
  for (Eigen::Index k = 0; k < count; ++k)
    for (int j = 0; j < m; ++j) out[k * m + j] = sampleValue(s, first + k, j);
}

/// \brief The inputs of \p in (m x N) made from \p s on the CPU: pose k's column is sample k; the
///        rates and second rates are emptied (zero). The times, guesses and the rest are kept.
///        BatchSolver then solves the very poses that DeviceBatchSolver solves from \p s.
/// \throws ModelError when \p s is not usable (checkSamples)
inline void fillInputs(const InputSamples& s, BatchInputs& in) {
  const std::string bad = checkSamples(s);
  if (!bad.empty()) throw ModelError("mbkin::fillInputs: " + bad);
  in.inputs.resize(s.slotCount(), s.count);
  in.inputRates.resize(0, 0);
  in.inputAccelerations.resize(0, 0);
  fillSamples(s, 0, s.count, in.inputs.data());
}

}  // namespace mbkin
