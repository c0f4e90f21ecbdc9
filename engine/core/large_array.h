#pragma once
// LargeVector<T>: std::vector whose big buffers (>= 1 MiB) are mapped on their own and
// marked MADV_HUGEPAGE, for the [frames x joints] arrays of Motion and Poses and the
// per-clip constraint terms.
//
// Why: such an array is written once, front to back, right after it is allocated, so
// every 4 KiB page costs a page fault. On the virtual machines we run on a fault costs
// ~35 us (measured: 64 MiB first-touched in 0.57 s), which made page faults the largest
// stage of a long clip and serialised two threads on the kernel's memory lock. With
// transparent huge pages in the default "madvise" mode, one fault maps 2 MiB (the same
// 64 MiB in 7 ms). Freed mappings are kept for reuse (up to 16 of them, 256 MiB in all),
// so a library run does not fault and zero its per-clip arrays again for every clip.
// Small buffers use operator new as usual (the malloc in use recycles them). Where the kernel has no huge page to give, the mapping falls back to 4 KiB pages:
// same behaviour as a plain vector, never an error. Sanitizer builds use operator new for
// every size, so ASan still checks these arrays.

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace motionmill {

namespace detail {
// Bytes from which a buffer gets its own huge-page mapping.
// From 1 MiB (half a huge page, so at most twice the bytes asked for): the arrays of
// clips of a few thousand frames are 1-2 MiB, and faulted in anew per clip otherwise.
inline constexpr std::size_t kLargeArrayBytes = std::size_t{1} << 20;
// Throws std::bad_alloc like operator new. `alignment` <= 4096 (a power of two).
void* allocate_large(std::size_t bytes, std::size_t alignment);
// `bytes` and `alignment`: the values given to allocate_large.
void deallocate_large(void* p, std::size_t bytes, std::size_t alignment) noexcept;
// False in sanitizer builds, where every buffer comes from operator new.
bool large_arrays_use_own_mappings() noexcept;
}  // namespace detail

template <class T>
struct LargeArrayAllocator {
  using value_type = T;
  LargeArrayAllocator() noexcept = default;
  template <class U>
  LargeArrayAllocator(const LargeArrayAllocator<U>&) noexcept {}  // NOLINT: rebinding, as std::allocator

  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(detail::allocate_large(n * sizeof(T), alignof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { detail::deallocate_large(p, n * sizeof(T), alignof(T)); }

  // resize(n) and LargeVector<T>(n) default-initialise, like new T[n]: numbers are not
  // zeroed first (every user overwrites them; a fresh mapping is zero anyway, and zeroing
  // it would only fault its pages in early). Eigen types do not zero in either case.
  template <class U>
  void construct(U* p) noexcept(noexcept(::new(static_cast<void*>(p)) U)) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }

  template <class U>
  bool operator==(const LargeArrayAllocator<U>&) const noexcept {
    return true;
  }
};

template <class T>
using LargeVector = std::vector<T, LargeArrayAllocator<T>>;

}  // namespace motionmill
