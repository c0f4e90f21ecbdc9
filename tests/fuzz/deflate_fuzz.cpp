// libFuzzer entry: level 1's encoder (io/hdf5/fast_deflate.h) must turn any input into a
// zlib stream that zlib inflates to the same bytes, within fast_zlib_bound. The first two
// bytes choose the segment size (0 = none), so block cuts are fuzzed too.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "io/hdf5/fast_deflate.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t segment = (std::size_t{data[0]} << 8 | data[1]) * 4;
  const std::span<const std::uint8_t> in(data + 2, size - 2);
  const std::size_t bound = motionmill::io::h5::fast_zlib_bound(in.size(), segment);
  std::vector<std::uint8_t> out(bound);
  const std::size_t n = motionmill::io::h5::fast_zlib_compress(in, segment, out.data());
  if (n + 8 > bound) __builtin_trap();  // the encoder's 8-byte writes need the slack
  std::vector<std::uint8_t> back(in.size() + 1);
  uLongf back_size = static_cast<uLongf>(back.size());
  if (uncompress(back.data(), &back_size, out.data(), static_cast<uLong>(n)) != Z_OK)
    __builtin_trap();
  if (back_size != in.size() ||
      (!in.empty() && std::memcmp(back.data(), in.data(), in.size()) != 0))
    __builtin_trap();
  return 0;
}
