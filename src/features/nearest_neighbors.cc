// OpenBLAS adapter, see nearest_neighbors.h.
#include "features/nearest_neighbors.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <mutex>

#include <cblas.h>
#if defined(__x86_64__)  // the AVX2 micro-tile needs the 16 ymm registers of x86-64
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
constexpr int kRows = 6;    // rows per micro-kernel (DotMicroTile)

// B in tiles of kCols columns: for each group of kGroup consecutive dimensions, the kCols x
// kGroup values of the tile's columns (64 bytes for int16 pairs and for int8 quads), each value
// less offset. Padding columns hold 0.
template <class T, int kGroup>
std::vector<T> PackTiles(const FloatDescriptors& b, int padded, int offset) {
  constexpr int kGroups = 128 / kGroup;
  std::vector<T> packed(static_cast<size_t>(padded) * 128, 0);
  for (int j = 0; j < b.rows(); ++j) {
    const int tile = j / kCols, c = j % kCols;
    for (int g = 0; g < kGroups; ++g)
      for (int t = 0; t < kGroup; ++t)
        packed[(static_cast<size_t>(tile) * kGroups + g) * kGroup * kCols + kGroup * c + t] =
            static_cast<T>(static_cast<int>(b(j, kGroup * g + t)) - offset);
  }
  return packed;
}

std::vector<int16_t> PackB(const FloatDescriptors& b, int padded) { return PackTiles<int16_t, 2>(b, padded, 0); }

// Two smallest (value, index) of 8 lanes, lexicographic with strict <: fed with increasing
// indices, a later equal value never displaces an earlier one (ties to the lower index).
__attribute__((target("avx2"), always_inline)) inline void UpdateTwoSmallest(__m256i v, __m256i idx, __m256i* d1,
                                                                             __m256i* d2, __m256i* i1, __m256i* i2) {
  const __m256i lt1 = _mm256_cmpgt_epi32(*d1, v), lt2 = _mm256_cmpgt_epi32(*d2, v);
  *i2 = _mm256_blendv_epi8(_mm256_blendv_epi8(*i2, idx, lt2), *i1, lt1);
  *i1 = _mm256_blendv_epi8(*i1, idx, lt1);
  *d2 = _mm256_min_epi32(*d2, _mm256_max_epi32(*d1, v));
  *d1 = _mm256_min_epi32(*d1, v);
}

__attribute__((target("avx2"), always_inline)) inline __m256i load(const int32_t* x) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(x));
}
__attribute__((target("avx2"), always_inline)) inline void store(int32_t* x, __m256i v) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(x), v);
}

// acc[k][h] = int32 dot products of A row arow[k] with the 16 columns of the packed B tile bp
// (h = 0: columns 0-7, h = 1: 8-15), k < kRows = 6: 12 accumulators, the two B vectors, the
// broadcast row pair and one product fill the 16 ymm registers. Each multiply-add is one asm
// pair (vpmaddwd, then vpaddd into the accumulator) so that the accumulators stay in their
// registers: GCC 12 otherwise rotates them through extra moves or spills them.
#define PSFM_MADD_ACC(acc, a, b)                                                                 \
  do {                                                                                          \
    __m256i product;                                                                            \
    asm("vpmaddwd %[bv], %[av], %[t]\n\tvpaddd %[t], %[c], %[c]"                                 \
        : [c] "+x"(acc), [t] "=&x"(product)                                                     \
        : [av] "x"(a), [bv] "x"(b));                                                            \
  } while (0)
__attribute__((target("avx2"), always_inline)) inline void DotMicroTile(const int16_t* const* arow, const int16_t* bp,
                                                                        __m256i (*acc)[2]) {
  const __m256i zero = _mm256_setzero_si256();
  __m256i a00 = zero, a01 = zero, a10 = zero, a11 = zero, a20 = zero, a21 = zero;
  __m256i a30 = zero, a31 = zero, a40 = zero, a41 = zero, a50 = zero, a51 = zero;
  const int16_t *r0 = arow[0], *r1 = arow[1], *r2 = arow[2], *r3 = arow[3], *r4 = arow[4], *r5 = arow[5];
  for (int p = 0; p < 64; ++p) {
    const __m256i b0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp + p * 2 * kCols));
    const __m256i b1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp + p * 2 * kCols + 16));
    int32_t pair;
#define PSFM_ROW_STEP(row, x0, x1)                   \
  std::memcpy(&pair, row + 2 * p, sizeof(pair));      \
  {                                                   \
    const __m256i av = _mm256_set1_epi32(pair);       \
    PSFM_MADD_ACC(x0, av, b0);                        \
    PSFM_MADD_ACC(x1, av, b1);                        \
  }
    PSFM_ROW_STEP(r0, a00, a01)
    PSFM_ROW_STEP(r1, a10, a11)
    PSFM_ROW_STEP(r2, a20, a21)
    PSFM_ROW_STEP(r3, a30, a31)
    PSFM_ROW_STEP(r4, a40, a41)
    PSFM_ROW_STEP(r5, a50, a51)
#undef PSFM_ROW_STEP
  }
  acc[0][0] = a00, acc[0][1] = a01, acc[1][0] = a10, acc[1][1] = a11, acc[2][0] = a20, acc[2][1] = a21;
  acc[3][0] = a30, acc[3][1] = a31, acc[4][0] = a40, acc[4][1] = a41, acc[5][0] = a50, acc[5][1] = a51;
}
#undef PSFM_MADD_ACC

// The AVX2 kernel: A and B as int16 (B packed by PackB).
struct Int16Kernel {
  using AElement = int16_t;
  using BElement = int16_t;
  __attribute__((target("avx2"), always_inline)) static void Tile(const int16_t* const* arow, const int16_t* bp,
                                                                  __m256i (*acc)[2]) {
    DotMicroTile(arow, bp, acc);
  }
};

// Where the CPU also has AVX-512 VNNI (with VL, on ymm registers): vpdpbusd multiplies 4 unsigned
// bytes of A by 4 signed bytes of B and adds the 4 products to an int32 lane, one instruction for
// what takes vpmaddwd + vpaddd for 2 dimensions. B's values (0-255) are stored as b - 128 (int8),
// so the tile gives a.(b - 128) = a.b - 128 sum(a), exact in int32 (|sum| < 2^23); the caller folds
// the -256 sum(a) of the distance into A's norms (ExactTwoNearest), so the distances and all the
// bookkeeping are those of the int16 kernel, bit for bit. B is packed in the same 16-column tiles,
// for dimension quad q: 16 x 4 int8 (64 bytes; PackTiles).
std::vector<int8_t> PackBSigned8(const FloatDescriptors& b, int padded) {
  // Padding columns: 0 stands for b = 128; their norm (kPaddingNorm, 2^29, against |256 sum(a)|
  // < 2^23 and real distances < 2^25) still keeps them last.
  return PackTiles<int8_t, 4>(b, padded, 128);
}

struct VnniKernel {
  using AElement = uint8_t;
  using BElement = int8_t;
  // Not inlined: the caller is compiled for AVX2 only. One call per 96 dot products.
  __attribute__((target("avx2,avx512f,avx512vl,avx512vnni"), noinline)) static void Tile(const uint8_t* const* arow,
                                                                                      const int8_t* bp,
                                                                                      __m256i (*acc)[2]) {
    __m256i x[kRows][2];
#pragma GCC unroll 6
    for (int k = 0; k < kRows; ++k) x[k][0] = x[k][1] = _mm256_setzero_si256();
    for (int q = 0; q < 32; ++q) {
      const __m256i b0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp + q * 4 * kCols));
      const __m256i b1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bp + q * 4 * kCols + 32));
#pragma GCC unroll 6
      for (int k = 0; k < kRows; ++k) {
        int32_t quad;
        std::memcpy(&quad, arow[k] + 4 * q, sizeof(quad));
        const __m256i av = _mm256_set1_epi32(quad);
        // acc += a (uint8) . b (int8), 4 per lane; asm so that the accumulator stays in its
        // register (with the intrinsic GCC 12 copies all 12 accumulators every step).
        asm("vpdpbusd %[bv], %[av], %[c]" : [c] "+v"(x[k][0]) : [av] "v"(av), [bv] "v"(b0));
        asm("vpdpbusd %[bv], %[av], %[c]" : [c] "+v"(x[k][1]) : [av] "v"(av), [bv] "v"(b1));
      }
    }
#pragma GCC unroll 6
    for (int k = 0; k < kRows; ++k) acc[k][0] = x[k][0], acc[k][1] = x[k][1];
  }
};

// Squared norm of the padding columns of B: larger than any real distance (< 2^25), so padding
// is only ever a neighbour where fewer than two real ones exist (and is then dropped).
constexpr int32_t kPaddingNorm = 1 << 29;

// Both directions of the two-nearest search, fused with the int16 product. For each block of
// block_rows rows of A (int16, L2-resident) and each 16-column tile of B (4 KB, L1-resident), in
// steps of kRows rows: the int32 dot products stay in registers (DotMicroTile), become
// distances d = |a|^2 + |b|^2 - 2 a.b (exact int32) and update (1) the two smallest per column
// of B over all rows (col_* arrays, padded entries; in registers during the tile) and (2) the
// two smallest per row of A in 8 lanes (lane l sees columns j = l mod 8 in increasing order),
// merged per row at the end of the block. Rows of A and columns of B are visited in increasing
// order, so strict comparisons give ties to the lower index, as the float fallback does.
template <class Kernel>
__attribute__((target("avx2"))) void FusedTwoNearest(const typename Kernel::AElement* a_rows, const int32_t* norm_a,
                                                    int na, const typename Kernel::BElement* packed,
                                                    const int32_t* norm_b, int nb, int padded, int block_rows,
                                                    int32_t* col_d1, int32_t* col_d2, int32_t* col_i1,
                                                    int32_t* col_i2, TwoNearest* a_to_b) {
  std::vector<int32_t> lanes(static_cast<size_t>(block_rows) * 32);  // per row: d1, d2, i1, i2 x 8 lanes
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), eight = _mm256_set1_epi32(8);
  for (int r0 = 0; r0 < na; r0 += block_rows) {
    const int m = std::min(block_rows, na - r0);
    for (int r = 0; r < m; ++r) {
      int32_t* s = lanes.data() + static_cast<size_t>(r) * 32;
      std::fill(s, s + 16, std::numeric_limits<int32_t>::max());
      std::fill(s + 16, s + 32, -1);
    }
    for (int j = 0; j < padded; j += kCols) {
      const typename Kernel::BElement* bp = packed + static_cast<size_t>(j / kCols) * 128 * kCols;
      const __m256i nb0 = load(norm_b + j), nb1 = load(norm_b + j + 8);
      const __m256i j0 = _mm256_add_epi32(_mm256_set1_epi32(j), iota), j1 = _mm256_add_epi32(j0, eight);
      __m256i c1a = load(col_d1 + j), c1b = load(col_d1 + j + 8), c2a = load(col_d2 + j), c2b = load(col_d2 + j + 8);
      __m256i ci1a = load(col_i1 + j), ci1b = load(col_i1 + j + 8), ci2a = load(col_i2 + j),
              ci2b = load(col_i2 + j + 8);
      for (int r = 0; r < m; r += kRows) {
        const int rows = std::min(kRows, m - r);
        const typename Kernel::AElement* arow[kRows];
        for (int k = 0; k < kRows; ++k) arow[k] = a_rows + static_cast<size_t>(r0 + r + std::min(k, rows - 1)) * 128;
        __m256i acc[kRows][2];
        Kernel::Tile(arow, bp, acc);
#pragma GCC unroll 8
        for (int k = 0; k < kRows; ++k) {
          if (k >= rows) break;
          const __m256i norm_row = _mm256_set1_epi32(norm_a[r0 + r + k]);
          const __m256i d0 = _mm256_sub_epi32(_mm256_add_epi32(nb0, norm_row), _mm256_slli_epi32(acc[k][0], 1));
          const __m256i d1 = _mm256_sub_epi32(_mm256_add_epi32(nb1, norm_row), _mm256_slli_epi32(acc[k][1], 1));
          const __m256i row_index = _mm256_set1_epi32(r0 + r + k);
          UpdateTwoSmallest(d0, row_index, &c1a, &c2a, &ci1a, &ci2a);
          UpdateTwoSmallest(d1, row_index, &c1b, &c2b, &ci1b, &ci2b);
          int32_t* s = lanes.data() + static_cast<size_t>(r + k) * 32;
          __m256i l1 = load(s), l2 = load(s + 8), li1 = load(s + 16), li2 = load(s + 24);
          UpdateTwoSmallest(d0, j0, &l1, &l2, &li1, &li2);
          UpdateTwoSmallest(d1, j1, &l1, &l2, &li1, &li2);
          store(s, l1), store(s + 8, l2), store(s + 16, li1), store(s + 24, li2);
        }
      }
      store(col_d1 + j, c1a), store(col_d1 + j + 8, c1b), store(col_d2 + j, c2a), store(col_d2 + j + 8, c2b);
      store(col_i1 + j, ci1a), store(col_i1 + j + 8, ci1b), store(col_i2 + j, ci2a), store(col_i2 + j + 8, ci2b);
    }
    // Merge each row's lanes in (distance, index) order; padding columns (index >= nb) are dropped.
    for (int r = 0; r < m; ++r) {
      const int32_t* s = lanes.data() + static_cast<size_t>(r) * 32;
      int32_t d1 = std::numeric_limits<int32_t>::max(), d2 = d1;
      int i1 = -1, i2 = -1;
      const auto merge = [&](int32_t v, int j) {
        if (j < 0 || j >= nb) return;
        if (v < d1 || (v == d1 && j < i1)) {
          d2 = d1, i2 = i1, d1 = v, i1 = j;
        } else if (v < d2 || (v == d2 && j < i2)) {
          d2 = v, i2 = j;
        }
      };
      for (int l = 0; l < 8; ++l) merge(s[l], s[16 + l]), merge(s[8 + l], s[24 + l]);
      const size_t i = static_cast<size_t>(r0 + r);
      a_to_b->index[2 * i] = i1;
      a_to_b->index[2 * i + 1] = i2;
      a_to_b->d2[2 * i] = static_cast<float>(d1);
      a_to_b->d2[2 * i + 1] = static_cast<float>(d2);
    }
  }
}

bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

bool HasAvx512Vnni() {
  static const bool has = HasAvx2() && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512vnni");
  return has;
}
#endif

// Distances of missing neighbours: report 0 as the FLANN adapter does (index -1).
void ZeroMissingDistances(TwoNearest* a_to_b, TwoNearest* b_to_a) {
  for (TwoNearest* t : {a_to_b, b_to_a}) {
    if (t == nullptr) continue;
    for (size_t k = 0; k < t->index.size(); ++k)
      if (t->index[k] < 0) t->d2[k] = 0.0f;
  }
}

}  // namespace

Eigen::VectorXf SquaredRowNorms(const FloatDescriptors& descriptors) {
  return descriptors.rowwise().squaredNorm();
}

void ExactTwoNearest(const FloatDescriptors& a, const Eigen::VectorXf& norms_a, const FloatDescriptors& b,
                     const Eigen::VectorXf& norms_b, TwoNearest* a_to_b, TwoNearest* b_to_a, int block_rows,
                     bool allow_integer_kernel, bool allow_vnni_kernel) {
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
#ifdef PSFM_NN_X86
  if (allow_integer_kernel && HasAvx2()) {
    const int padded = (nb + kCols - 1) / kCols * kCols;
    std::vector<int32_t> norm_a(na), norm_b(padded, kPaddingNorm);
    for (int i = 0; i < na; ++i) norm_a[i] = static_cast<int32_t>(norms_a[i]);
    for (int j = 0; j < nb; ++j) norm_b[j] = static_cast<int32_t>(norms_b[j]);
    std::vector<int32_t> d1(padded, std::numeric_limits<int32_t>::max()), d2 = d1, i1(padded, -1), i2 = i1;
    const int rows = std::min(block_rows, na);
    if (allow_vnni_kernel && HasAvx512Vnni()) {
      const std::vector<int8_t> packed = PackBSigned8(b, padded);
      std::vector<uint8_t> a8(static_cast<size_t>(na) * 128);
      for (int i = 0; i < na; ++i) {
        int32_t sum = 0;
        for (int c = 0; c < 128; ++c) {
          a8[static_cast<size_t>(i) * 128 + c] = static_cast<uint8_t>(a(i, c));
          sum += static_cast<int32_t>(a(i, c));
        }
        norm_a[i] -= 256 * sum;  // d = |a|^2 + |b|^2 - 2 (a.(b - 128) + 128 sum(a))
      }
      FusedTwoNearest<VnniKernel>(a8.data(), norm_a.data(), na, packed.data(), norm_b.data(), nb, padded, rows,
                                  d1.data(), d2.data(), i1.data(), i2.data(), a_to_b);
    } else {
      const std::vector<int16_t> packed = PackB(b, padded);
      std::vector<int16_t> a16(static_cast<size_t>(na) * 128);
      for (int i = 0; i < na; ++i)
        for (int c = 0; c < 128; ++c) a16[static_cast<size_t>(i) * 128 + c] = static_cast<int16_t>(a(i, c));
      FusedTwoNearest<Int16Kernel>(a16.data(), norm_a.data(), na, packed.data(), norm_b.data(), nb, padded, rows,
                                   d1.data(), d2.data(), i1.data(), i2.data(), a_to_b);
    }
    if (b_to_a != nullptr) {
      for (int j = 0; j < nb; ++j) {
        b_to_a->index[2 * j] = i1[j];
        b_to_a->index[2 * j + 1] = i2[j];
        b_to_a->d2[2 * j] = static_cast<float>(d1[j]);
        b_to_a->d2[2 * j + 1] = static_cast<float>(d2[j]);
      }
    }
    ZeroMissingDistances(a_to_b, b_to_a);
    return;
  }
#endif
  const int rows = std::min(block_rows, na);
  std::vector<float> dot(static_cast<size_t>(rows) * nb);
  const float* nbp = norms_b.data();
  // Column (b -> a) state, structure of arrays so that the update loop vectorises.
  const bool both = b_to_a != nullptr;
  std::vector<float> c1(both ? nb : 0, kInf), c2(both ? nb : 0, kInf);
  std::vector<int> ci1(both ? nb : 0, -1), ci2(both ? nb : 0, -1);
  std::vector<float> d(nb);
  for (int r0 = 0; r0 < na; r0 += rows) {
    const int m = std::min(rows, na - r0);
    // dot = a[r0 : r0 + m] * b^T (row-major m x nb).
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, m, nb, 128, 1.0f, a.data() + static_cast<size_t>(r0) * 128,
                128, b.data(), 128, 0.0f, dot.data(), nb);
    for (int r = 0; r < m; ++r) {
      const int i = r0 + r;
      const float ni = norms_a[i];
      const float* row = dot.data() + static_cast<size_t>(r) * nb;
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
  ZeroMissingDistances(a_to_b, b_to_a);
}

const char* ExactKernelName() {
#ifdef PSFM_NN_X86
  if (HasAvx512Vnni()) return "avx512-vnni";
  if (HasAvx2()) return "avx2";
#endif
  return "float";
}

}  // namespace psfm
