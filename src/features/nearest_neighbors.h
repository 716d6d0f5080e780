// Exact two-nearest-neighbour search between two descriptor sets, both directions from one
// blocked matrix product of the descriptors. Where the CPU has AVX2 (checked at run time; the
// code is compiled with per-function target attributes, no -mavx2/-march flag): int16 products
// (vpmaddwd) in 6-row x 16-column register tiles, fused with the two-nearest bookkeeping of both
// directions (int32 distances, never stored as a matrix); where it also has AVX-512 VNNI, the
// same tiles with uint8 x int8 products (vpdpbusd, 4 dimensions per instruction). Elsewhere (the portable fallback): a
// float GEMM (OpenBLAS adapter: the only file that includes cblas.h) and scalar bookkeeping.
//
// Descriptors are the uint8 RootSIFT rows of sift.h stored as float (values must be integers in
// [0, 255]): every product and partial sum is an integer below 2^24, so both kernels are exact
// whatever the summation order and the result is bit-identical to a naive integer loop
// (deterministic, independent of the kernel and the thread count).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace psfm {

using FloatDescriptors = Eigen::Matrix<float, Eigen::Dynamic, 128, Eigen::RowMajor>;

// Two nearest neighbours of each query row: index[2 i + k] (-1 when the other set has fewer
// than k + 1 rows) and squared L2 distance d2[2 i + k] in uint8 units. Ties go to the lower index.
struct TwoNearest {
  std::vector<int> index;
  std::vector<float> d2;
};

// Squared L2 norm of every row.
Eigen::VectorXf SquaredRowNorms(const FloatDescriptors& descriptors);

// Exact two nearest neighbours of every row of a in b (a_to_b) and of every row of b in a
// (b_to_a, may be null). norms_* are SquaredRowNorms of each set. Works in blocks of
// block_rows rows of a (scratch memory: AVX2: a and b as int16 plus 16 bytes per row of b and
// 128 per row of the block; fallback: block_rows x b.rows() floats). Runs on the calling thread
// (one BLAS thread: the caller parallelises over pairs).
// allow_integer_kernel = false forces the float GEMM; allow_vnni_kernel = false the int16 AVX2
// kernel where the CPU has AVX-512 VNNI (tests compare all three).
void ExactTwoNearest(const FloatDescriptors& a, const Eigen::VectorXf& norms_a, const FloatDescriptors& b,
                     const Eigen::VectorXf& norms_b, TwoNearest* a_to_b, TwoNearest* b_to_a, int block_rows = 256,
                     bool allow_integer_kernel = true, bool allow_vnni_kernel = true);

// Which kernel ExactTwoNearest uses on this CPU: "avx512-vnni", "avx2" or "float".
const char* ExactKernelName();

}  // namespace psfm
