// A cache of OpenCV's large pixel buffers for the extraction stage.
//
// OpenCV's SIFT builds a Gaussian and a DoG pyramid in every detect() and compute() call
// (about 1.5 GB at 3200 px, with the doubled first octave) and frees it again. glibc serves
// blocks that large with mmap, so every call faults in and zeroes all their pages anew: on a
// 4000 x 3000 image, 763,623 page faults and about a third of the extraction's CPU time. While
// a ScopedBufferCache lives, OpenCV's default allocator keeps freed blocks of at least 1 MiB
// (up to max_bytes in all) and hands them out again for requests of the same size, so the
// pyramids of images of one size reuse the same memory. Pixel values are unchanged: the
// extracted features are bit-identical with and without the cache.
#pragma once

#include <cstddef>

namespace psfm {

class ScopedBufferCache {
 public:
  // Scopes may nest or overlap across threads; the first one installs the cache (with its
  // max_bytes), the last one to end removes it.
  explicit ScopedBufferCache(size_t max_bytes);
  ~ScopedBufferCache();  // restores OpenCV's previous allocator and frees the cached blocks
  ScopedBufferCache(const ScopedBufferCache&) = delete;
  ScopedBufferCache& operator=(const ScopedBufferCache&) = delete;
};

// Statistics of the cache since the process started (tests, benchmarks).
struct BufferCacheStats {
  size_t hits = 0;    // large requests served from the cache
  size_t misses = 0;  // large requests that allocated
  size_t cached_bytes = 0;  // held now
};
BufferCacheStats GetBufferCacheStats();

}  // namespace psfm
