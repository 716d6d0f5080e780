#include "features/opencv_buffers.h"

#include <iterator>
#include <map>
#include <mutex>

#include <opencv2/core.hpp>

#include "core/check.h"

namespace psfm {
namespace {

constexpr size_t kMinCachedBytes = size_t{1} << 20;

// cv::MatAllocator that recycles large blocks while at least one scope is open.
class RecyclingAllocator final : public cv::MatAllocator {
 public:
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data0, size_t* step, cv::AccessFlag,
                         cv::UMatUsageFlags) const override {
    // Row-major: the last dimension is contiguous; a caller's explicit steps are kept.
    size_t bytes = CV_ELEM_SIZE(type);
    for (int i = dims - 1; i >= 0; --i) {
      if (step) {
        if (data0 && step[i] != cv::Mat::AUTO_STEP) {
          PSFM_CHECK(bytes <= step[i]);
          bytes = step[i];
        } else {
          step[i] = bytes;
        }
      }
      bytes *= static_cast<size_t>(sizes[i]);
    }
    uchar* data = static_cast<uchar*>(data0);
    if (!data && bytes >= kMinCachedBytes) data = static_cast<uchar*>(Take(bytes));
    if (!data) data = static_cast<uchar*>(cv::fastMalloc(bytes));
    cv::UMatData* u = new cv::UMatData(this);
    u->data = u->origdata = data;
    u->size = bytes;
    if (data0) u->flags |= cv::UMatData::USER_ALLOCATED;
    return u;
  }

  bool allocate(cv::UMatData* u, cv::AccessFlag, cv::UMatUsageFlags) const override { return u != nullptr; }

  void deallocate(cv::UMatData* u) const override {
    if (!u) return;
    PSFM_CHECK(u->urefcount == 0 && u->refcount == 0);
    if (!(u->flags & cv::UMatData::USER_ALLOCATED)) {
      if (u->size < kMinCachedBytes || !Keep(u->origdata, u->size)) cv::fastFree(u->origdata);
      u->origdata = nullptr;
    }
    delete u;
  }

  void Open(size_t max_bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (scopes_++ == 0) {
      max_bytes_ = max_bytes;
      previous_ = cv::Mat::getDefaultAllocator();
      cv::Mat::setDefaultAllocator(this);
    }
  }

  void Close() {
    std::lock_guard<std::mutex> lock(mutex_);
    PSFM_CHECK(scopes_ > 0);
    if (--scopes_ > 0) return;
    cv::Mat::setDefaultAllocator(previous_);
    for (const auto& [bytes, data] : free_) cv::fastFree(data);
    free_.clear();
    cached_bytes_ = 0;
  }

  BufferCacheStats Stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return BufferCacheStats{hits_, misses_, cached_bytes_};
  }

 private:
  // A cached block of exactly `bytes` (nullptr: none). On a miss, cached blocks are freed until
  // the new one fits under max_bytes_ (images of another size leave blocks nobody asks for).
  void* Take(size_t bytes) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (scopes_ == 0) return nullptr;
    auto it = free_.find(bytes);
    if (it != free_.end()) {
      void* data = it->second;
      free_.erase(it);
      cached_bytes_ -= bytes;
      ++hits_;
      return data;
    }
    ++misses_;
    while (!free_.empty() && cached_bytes_ + bytes > max_bytes_) {
      auto largest = std::prev(free_.end());
      cached_bytes_ -= largest->first;
      cv::fastFree(largest->second);
      free_.erase(largest);
    }
    return nullptr;
  }

  // Keeps a freed block for reuse; false when the cache is closed or full.
  bool Keep(void* data, size_t bytes) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (scopes_ == 0 || cached_bytes_ + bytes > max_bytes_) return false;
    free_.emplace(bytes, data);
    cached_bytes_ += bytes;
    return true;
  }

  mutable std::mutex mutex_;
  mutable std::multimap<size_t, void*> free_;
  mutable size_t cached_bytes_ = 0;
  mutable size_t hits_ = 0, misses_ = 0;
  size_t max_bytes_ = 0;
  int scopes_ = 0;
  cv::MatAllocator* previous_ = nullptr;
};

// Never destroyed: Mats it allocated may be released after the last scope, or at exit.
RecyclingAllocator& Allocator() {
  static RecyclingAllocator* allocator = new RecyclingAllocator;
  return *allocator;
}

}  // namespace

ScopedBufferCache::ScopedBufferCache(size_t max_bytes) { Allocator().Open(max_bytes); }

ScopedBufferCache::~ScopedBufferCache() { Allocator().Close(); }

BufferCacheStats GetBufferCacheStats() { return Allocator().Stats(); }

}  // namespace psfm
