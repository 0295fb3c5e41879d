#include "pipeline/memory_policy.h"

#include <c10/core/CPUAllocator.h>
#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <map>
#include <mutex>
#include <new>
#include <unordered_map>
#include <vector>

namespace tistsl::pipeline {

namespace {

constexpr std::size_t kLargeBlock = 64 << 10;  // smaller tensors stay with glibc's heap
constexpr std::size_t kHugePage = 2 << 20;
// Mapped bytes beyond 1.125x the peak of live ones that the cache keeps before it unmaps. With a
// single huge page of slack, a frame whose tensor sizes vary (GRU levels, encoder stages) kept
// evicting blocks it needed again: ~115 fresh mappings per 256x320 frame, each faulting its pages
// in (the GRU update at 1/4 took 2 ms instead of 0.1 ms). With 64 MiB, 256x320 frames still
// remapped 1.5 to 12 blocks each (both presets, fp32 and bf16), and a fresh huge-page mapping can
// stall in compaction: one 3D convolution took 21 ms instead of 4.4. With 128 MiB none does, for
// 2-5% of a frame; at 1024x1280 the peak resident set grows by ~65 MB (docs/speed.md).
constexpr std::size_t kTrimSlack = std::size_t{128} << 20;

// Sizes round up to 64 KiB, or to whole huge pages from 2 MiB on, so tensors of nearly equal
// size share blocks.
std::size_t block_size(std::size_t bytes) {
  const std::size_t step = bytes >= kHugePage ? kHugePage : kLargeBlock;
  return (bytes + step - 1) / step * step;
}

class CachingCpuAllocator final : public c10::Allocator {
 public:
  explicit CachingCpuAllocator(c10::Allocator* fallback) : fallback_(fallback) {}

  c10::DataPtr allocate(std::size_t bytes) const override {
    if (bytes < kLargeBlock) return fallback_->allocate(bytes);
    const std::size_t size = block_size(bytes);
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t got = size;
    void* data = take_cached(size, &got);
    if (data == nullptr) {
      trim_for(size);
      data = map_block(size);
    }
    live_[data] = got;
    live_bytes_ += got;
    peak_live_bytes_ = std::max(peak_live_bytes_, live_bytes_);
    // oneDNN frees through raw_deleter() with the data pointer alone, so context == data.
    return {data, data, &release, c10::Device(c10::DeviceType::CPU)};
  }

  c10::DeleterFnPtr raw_deleter() const override { return &release; }

  std::size_t free_bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return free_bytes_;
  }

  // Returns a large block to the cache; false when `data` is not one of ours.
  bool give_back(void* data) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = live_.find(data);
    if (it == live_.end()) return false;
    free_[it->second].push_back(data);
    free_bytes_ += it->second;
    live_bytes_ -= it->second;
    live_.erase(it);
    return true;
  }

  c10::DeleterFnPtr fallback_deleter() const { return fallback_->raw_deleter(); }

 private:
  // The smallest cached block of at least `size` and at most 1.25x it (mutex held).
  void* take_cached(std::size_t size, std::size_t* got) const {
    const auto it = free_.lower_bound(size);
    if (it == free_.end() || it->first > size + size / 4) return nullptr;
    void* data = it->second.back();
    *got = it->first;
    free_bytes_ -= it->first;
    it->second.pop_back();
    if (it->second.empty()) free_.erase(it);
    return data;
  }

  // Before mapping `size` new bytes, unmaps cached blocks, largest first, until everything mapped
  // stays within 1.125x the peak of live bytes plus kTrimSlack: the cache never holds much more
  // than the busiest moment needed (mutex held).
  void trim_for(std::size_t size) const {
    const std::size_t peak = std::max(peak_live_bytes_, live_bytes_ + size);
    const std::size_t limit = peak + peak / 8 + kTrimSlack;
    while (!free_.empty() && live_bytes_ + free_bytes_ + size > limit) {
      const auto largest = std::prev(free_.end());
      munmap(largest->second.back(), largest->first);
      free_bytes_ -= largest->first;
      largest->second.pop_back();
      if (largest->second.empty()) free_.erase(largest);
    }
  }

  static void* map_block(std::size_t size) {
    void* data = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (data == MAP_FAILED) throw std::bad_alloc();
    // A hint: 512x fewer page faults where transparent huge pages are allowed.
    if (size >= kHugePage) madvise(data, size, MADV_HUGEPAGE);
    return data;
  }

  static void release(void* context);

  c10::Allocator* fallback_;
  mutable std::mutex mutex_;
  mutable std::map<std::size_t, std::vector<void*>> free_;  // block size -> unused blocks
  mutable std::unordered_map<void*, std::size_t> live_;     // blocks in use -> size
  mutable std::size_t live_bytes_ = 0;
  mutable std::size_t free_bytes_ = 0;
  mutable std::size_t peak_live_bytes_ = 0;
};

CachingCpuAllocator* instance = nullptr;

void CachingCpuAllocator::release(void* data) {
  if (!instance->give_back(data)) instance->fallback_deleter()(data);
}

}  // namespace

void install_caching_allocator() {
  const char* policy = std::getenv("TISTSL_ALLOCATOR");
  if (policy != nullptr && std::strcmp(policy, "system") == 0) return;
  if (instance != nullptr) return;
#if defined(__GLIBC__)
  // oneDNN's scratchpads and reordered weights (plain malloc, up to a few MiB per convolution)
  // come from the heap instead of a fresh mapping per call (32 MiB is glibc's largest setting).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  static CachingCpuAllocator allocator(c10::GetDefaultCPUAllocator());
  instance = &allocator;
  c10::SetCPUAllocator(instance, /*priority=*/1);
}

std::size_t cached_free_bytes() { return instance == nullptr ? 0 : instance->free_bytes(); }

}  // namespace tistsl::pipeline
