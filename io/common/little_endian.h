#pragma once
// Little-endian integers in byte buffers (file formats: .npy headers, HDF5 headers),
// whatever the host's byte order.

#include <cstddef>
#include <cstdint>

namespace motionmill::io {

// The n <= 8 bytes at p as an unsigned little-endian integer.
inline std::uint64_t load_le(const std::uint8_t* p, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v |= std::uint64_t{p[i]} << (8 * i);
  return v;
}

inline void store_le32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace motionmill::io
