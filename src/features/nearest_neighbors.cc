// OpenBLAS adapter, see nearest_neighbors.h.
#include "features/nearest_neighbors.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <mutex>

#include <cblas.h>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PSFM_NN_X86 1
#endif

#include "core/check.h"

namespace psfm {

namespace {
// psfm parallelises over pairs itself; a multi-threaded BLAS inside each worker would
// oversubscribe the cores. OpenBLAS's thread count is process-wide, so it is set once.
void UseOneBlasThread() {
  static std::once_flag once;
  std::call_once(once, [] { openblas_set_num_threads(1); });
}

#ifdef PSFM_NN_X86
// Integer kernel for x86 with AVX2 (checked at run time): descriptors as int16, pairs of
// dimensions multiplied and summed by vpmaddwd into int32 (exact), twice the multiply rate of
// float FMA. B is packed in tiles of 16 columns: for dimension pair p, 16 x 2 int16 (64 bytes).
constexpr int kCols = 16;   // columns per packed tile (two 8-lane int32 accumulators)
constexpr int kRows = 4;    // rows per micro-kernel
constexpr int kTile = 256;  // columns per L2-resident tile of B

std::vector<int16_t> PackB(const FloatDescriptors& b, int padded) {
  std::vector<int16_t> packed(static_cast<size_t>(padded) * 128, 0);
  for (int j = 0; j < b.rows(); ++j) {
    const int tile = j / kCols, c = j % kCols;
    for (int p = 0; p < 64; ++p)
      for (int t = 0; t < 2; ++t)
        packed[(static_cast<size_t>(tile) * 64 + p) * 2 * kCols + 2 * c + t] = static_cast<int16_t>(b(j, 2 * p + t));
  }
  return packed;
}

// dot[r * stride + j] = a16 row (r0 + r) . b column j, for r < m and all padded columns.
// MADD(acc, a, b) adds the pairwise int16 products of a and b to the int32 lanes of acc (a macro
// so that a fused variant, e.g. AVX-VNNI vpdpwssd, is one line; it measured no faster here).
#define PSFM_DOT_BLOCK(NAME, TARGET, MADD)                                                              \
  __attribute__((target(TARGET))) void NAME(const int16_t* a16, int m, const int16_t* packed, int padded, \
                                            float* dot, int stride) {                                    \
    for (int t0 = 0; t0 < padded; t0 += kTile) {                                                         \
      const int t1 = std::min(padded, t0 + kTile);                                                       \
      for (int r = 0; r < m; r += kRows) {                                                               \
        const int rows = std::min(kRows, m - r);                                                         \
        const int16_t* arow[kRows];                                                                      \
        for (int k = 0; k < kRows; ++k) arow[k] = a16 + static_cast<size_t>(r + std::min(k, rows - 1)) * 128; \
        for (int j = t0; j < t1; j += kCols) {                                                           \
          const int16_t* bp = packed + static_cast<size_t>(j / kCols) * 64 * 2 * kCols;                  \
          __m256i acc[kRows][2];                                                                         \
          for (int k = 0; k < kRows; ++k) acc[k][0] = acc[k][1] = _mm256_setzero_si256();                \
          for (int p = 0; p < 64; ++p) {                                                                 \
            const __m256i b0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp + p * 2 * kCols)); \
            const __m256i b1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp + p * 2 * kCols + 16)); \
            for (int k = 0; k < kRows; ++k) {                                                            \
              int32_t pair;                                                                              \
              std::memcpy(&pair, arow[k] + 2 * p, sizeof(pair));                                         \
              const __m256i av = _mm256_set1_epi32(pair);                                                \
              acc[k][0] = MADD(acc[k][0], av, b0);                                                       \
              acc[k][1] = MADD(acc[k][1], av, b1);                                                       \
            }                                                                                            \
          }                                                                                              \
          for (int k = 0; k < rows; ++k) {                                                               \
            float* out = dot + static_cast<size_t>(r + k) * stride + j;                                  \
            _mm256_storeu_ps(out, _mm256_cvtepi32_ps(acc[k][0]));                                        \
            _mm256_storeu_ps(out + 8, _mm256_cvtepi32_ps(acc[k][1]));                                    \
          }                                                                                              \
        }                                                                                                \
      }                                                                                                  \
    }                                                                                                    \
  }
#define PSFM_MADD_AVX2(acc, a, b) _mm256_add_epi32(acc, _mm256_madd_epi16(a, b))
PSFM_DOT_BLOCK(DotBlockAvx2, "avx2", PSFM_MADD_AVX2)
#undef PSFM_DOT_BLOCK
#undef PSFM_MADD_AVX2

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
#endif

}  // namespace

Eigen::VectorXf SquaredRowNorms(const FloatDescriptors& descriptors) {
  return descriptors.rowwise().squaredNorm();
}

void ExactTwoNearest(const FloatDescriptors& a, const Eigen::VectorXf& norms_a, const FloatDescriptors& b,
                     const Eigen::VectorXf& norms_b, TwoNearest* a_to_b, TwoNearest* b_to_a, int block_rows,
                     bool allow_integer_kernel) {
  PSFM_CHECK(a_to_b != nullptr && block_rows > 0);
  PSFM_CHECK(norms_a.size() == a.rows() && norms_b.size() == b.rows());
  UseOneBlasThread();
  const int na = static_cast<int>(a.rows()), nb = static_cast<int>(b.rows());
  constexpr float kInf = std::numeric_limits<float>::infinity();
  a_to_b->index.assign(2 * static_cast<size_t>(na), -1);
  a_to_b->d2.assign(2 * static_cast<size_t>(na), kInf);
  if (b_to_a != nullptr) {
    b_to_a->index.assign(2 * static_cast<size_t>(nb), -1);
    b_to_a->d2.assign(2 * static_cast<size_t>(nb), kInf);
  }
  if (na == 0 || nb == 0) return;
  const int rows = std::min(block_rows, na);
#ifdef PSFM_NN_X86
  const bool integer_kernel = allow_integer_kernel && HasAvx2();
#else
  const bool integer_kernel = false;
#endif
  const int padded = integer_kernel ? (nb + kCols - 1) / kCols * kCols : nb;  // row stride of dot
  std::vector<float> dot(static_cast<size_t>(rows) * padded);
  std::vector<int16_t> packed;
  std::vector<int16_t> a16;
#ifdef PSFM_NN_X86
  if (integer_kernel) {
    packed = PackB(b, padded);
    a16.resize(static_cast<size_t>(na) * 128);
    for (int i = 0; i < na; ++i)
      for (int c = 0; c < 128; ++c) a16[static_cast<size_t>(i) * 128 + c] = static_cast<int16_t>(a(i, c));
  }
#endif
  const float* nbp = norms_b.data();
  // Column (b -> a) state, structure of arrays so that the update loop vectorises.
  const bool both = b_to_a != nullptr;
  std::vector<float> c1(both ? nb : 0, kInf), c2(both ? nb : 0, kInf);
  std::vector<int> ci1(both ? nb : 0, -1), ci2(both ? nb : 0, -1);
  std::vector<float> d(nb);
  for (int r0 = 0; r0 < na; r0 += rows) {
    const int m = std::min(rows, na - r0);
    // dot = a[r0 : r0 + m] * b^T (row-major m x nb, row stride padded).
#ifdef PSFM_NN_X86
    if (integer_kernel)
      DotBlockAvx2(a16.data() + static_cast<size_t>(r0) * 128, m, packed.data(), padded, dot.data(), padded);
    else
#endif
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, m, nb, 128, 1.0f, a.data() + static_cast<size_t>(r0) * 128,
                128, b.data(), 128, 0.0f, dot.data(), padded);
    for (int r = 0; r < m; ++r) {
      const int i = r0 + r;
      const float ni = norms_a[i];
      const float* row = dot.data() + static_cast<size_t>(r) * padded;
      // Exact: integers below 2^24 (see the header).
      for (int j = 0; j < nb; ++j) d[j] = ni + nbp[j] - 2.0f * row[j];
      if (both) {
        // Branch-free two-smallest update; strict < keeps the lower row index on ties.
        float* c1p = c1.data();
        float* c2p = c2.data();
        int* i1p = ci1.data();
        int* i2p = ci2.data();
        for (int j = 0; j < nb; ++j) {
          const float v = d[j];
          const bool lt1 = v < c1p[j], lt2 = v < c2p[j];
          c2p[j] = lt1 ? c1p[j] : (lt2 ? v : c2p[j]);
          i2p[j] = lt1 ? i1p[j] : (lt2 ? i : i2p[j]);
          c1p[j] = lt1 ? v : c1p[j];
          i1p[j] = lt1 ? i : i1p[j];
        }
      }
      // Row (a -> b): per-lane two smallest over j = l mod kLanes, then merged in (d, j) order.
      constexpr int kLanes = 16;
      float l1[kLanes], l2[kLanes];
      int li1[kLanes], li2[kLanes];
      for (int l = 0; l < kLanes; ++l) l1[l] = l2[l] = kInf, li1[l] = li2[l] = -1;
      int j0 = 0;
      for (; j0 + kLanes <= nb; j0 += kLanes) {
        for (int l = 0; l < kLanes; ++l) {
          const float v = d[j0 + l];
          const bool lt1 = v < l1[l], lt2 = v < l2[l];
          l2[l] = lt1 ? l1[l] : (lt2 ? v : l2[l]);
          li2[l] = lt1 ? li1[l] : (lt2 ? j0 + l : li2[l]);
          l1[l] = lt1 ? v : l1[l];
          li1[l] = lt1 ? j0 + l : li1[l];
        }
      }
      float d1 = kInf, d2 = kInf;
      int i1 = -1, i2 = -1;
      const auto merge = [&](float v, int j) {
        if (j < 0) return;
        if (v < d1 || (v == d1 && j < i1)) {
          d2 = d1, i2 = i1, d1 = v, i1 = j;
        } else if (v < d2 || (v == d2 && j < i2)) {
          d2 = v, i2 = j;
        }
      };
      for (int l = 0; l < kLanes; ++l) merge(l1[l], li1[l]), merge(l2[l], li2[l]);
      for (int j = j0; j < nb; ++j) merge(d[j], j);
      a_to_b->index[2 * i] = i1;
      a_to_b->index[2 * i + 1] = i2;
      a_to_b->d2[2 * i] = d1;
      a_to_b->d2[2 * i + 1] = d2;
    }
  }
  if (both) {
    for (int j = 0; j < nb; ++j) {
      b_to_a->index[2 * j] = ci1[j];
      b_to_a->index[2 * j + 1] = ci2[j];
      b_to_a->d2[2 * j] = c1[j];
      b_to_a->d2[2 * j + 1] = c2[j];
    }
  }
  // Distances of missing neighbours: report 0 as the FLANN adapter does (index -1).
  for (TwoNearest* t : {a_to_b, b_to_a}) {
    if (t == nullptr) continue;
    for (size_t k = 0; k < t->index.size(); ++k)
      if (t->index[k] < 0) t->d2[k] = 0.0f;
  }
}

}  // namespace psfm
