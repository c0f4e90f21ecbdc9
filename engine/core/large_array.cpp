#include "engine/core/large_array.h"

#include <sys/mman.h>

#include <algorithm>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace motionmill::detail {

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kOwnMappings = false;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kOwnMappings = false;
#else
constexpr bool kOwnMappings = true;
#endif
#else
constexpr bool kOwnMappings = true;
#endif

bool own_mapping(std::size_t bytes) { return kOwnMappings && bytes >= kLargeArrayBytes; }

std::align_val_t new_alignment(std::size_t alignment) {
  return std::align_val_t(std::max<std::size_t>(alignment, __STDCPP_DEFAULT_NEW_ALIGNMENT__));
}

}  // namespace

namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;
// Freed mappings kept for reuse: a library run allocates the same few [F x J] arrays per
// clip, and a fresh mapping costs its page faults and the kernel's zeroing again.
constexpr std::size_t kCacheBytes = std::size_t{256} << 20;
constexpr std::size_t kCacheEntries = 16;

struct Mapping {
  void* p;
  std::size_t bytes;  // whole huge pages
};

struct MappingCache {
  std::mutex mutex;
  std::vector<Mapping> free;                    // unused, kept mapped
  std::unordered_map<void*, std::size_t> live;  // handed out: their true size
  std::size_t free_bytes = 0;
};

MappingCache& cache() {
  static MappingCache* c = new MappingCache();  // never destroyed: vectors may outlive statics
  return *c;
}

}  // namespace

bool large_arrays_use_own_mappings() noexcept { return kOwnMappings; }

void* allocate_large(std::size_t bytes, std::size_t alignment) {
  if (!own_mapping(bytes)) return ::operator new(bytes, new_alignment(alignment));
  const std::size_t size = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  MappingCache& c = cache();
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    // Best fit among the kept mappings, at most twice the size asked for; of equal fits
    // the one freed last, whose lines are the likeliest still in cache: the next clip's
    // first writes to it then hit the cache instead of reading lines from memory. (Taking
    // the one freed first cost 18% more CPU at 2 threads than at 1, FK 70% more, when two
    // clips in flight outgrow the L3: library (b) 0.63 -> 0.58 s per 400k frames with the
    // last.)
    auto best = c.free.end();
    for (auto it = c.free.begin(); it != c.free.end(); ++it) {
      if (it->bytes >= size && it->bytes <= 2 * size && (best == c.free.end() || it->bytes <= best->bytes)) best = it;
    }
    if (best != c.free.end()) {
      const Mapping m = *best;
      c.free.erase(best);
      c.free_bytes -= m.bytes;
      c.live.emplace(m.p, m.bytes);
      return m.p;
    }
  }
  void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  // Advice only: without transparent huge pages the mapping keeps 4 KiB pages.
  (void)madvise(p, size, MADV_HUGEPAGE);
  std::lock_guard<std::mutex> lock(c.mutex);
  c.live.emplace(p, size);
  return p;
}

void deallocate_large(void* p, std::size_t bytes, std::size_t alignment) noexcept {
  if (p == nullptr) return;
  if (!own_mapping(bytes)) {
    ::operator delete(p, new_alignment(alignment));
    return;
  }
  MappingCache& c = cache();
  std::size_t size = 0;
  {
    std::lock_guard<std::mutex> lock(c.mutex);
    const auto it = c.live.find(p);
    if (it == c.live.end()) return;  // not ours: cannot happen through LargeArrayAllocator
    size = it->second;
    c.live.erase(it);
    if (c.free.size() < kCacheEntries && c.free_bytes + size <= kCacheBytes) {
      c.free.push_back({p, size});
      c.free_bytes += size;
      return;
    }
  }
  munmap(p, size);
}

}  // namespace motionmill::detail
