#include "engine/core/large_array.h"

#include <sys/mman.h>

#include <algorithm>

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

void* allocate_large(std::size_t bytes, std::size_t alignment) {
  if (!own_mapping(bytes)) return ::operator new(bytes, new_alignment(alignment));
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  // Advice only: without transparent huge pages the mapping keeps 4 KiB pages.
  (void)madvise(p, bytes, MADV_HUGEPAGE);
  return p;
}

void deallocate_large(void* p, std::size_t bytes, std::size_t alignment) noexcept {
  if (p == nullptr) return;
  if (!own_mapping(bytes)) {
    ::operator delete(p, new_alignment(alignment));
    return;
  }
  munmap(p, bytes);
}

}  // namespace motionmill::detail
