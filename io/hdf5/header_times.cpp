#include "io/hdf5/header_times.h"

#include <algorithm>
#include <array>
#include <fstream>
#include <vector>

#include "io/common/little_endian.h"

namespace motionmill::io {

namespace {

constexpr std::uint32_t rotl(std::uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }

void mix(std::uint32_t& a, std::uint32_t& b, std::uint32_t& c) {
  a -= c, a ^= rotl(c, 4), c += b;
  b -= a, b ^= rotl(a, 6), a += c;
  c -= b, c ^= rotl(b, 8), b += a;
  a -= c, a ^= rotl(c, 16), c += b;
  b -= a, b ^= rotl(a, 19), a += c;
  c -= b, c ^= rotl(b, 4), b += a;
}

void final_mix(std::uint32_t& a, std::uint32_t& b, std::uint32_t& c) {
  c ^= b, c -= rotl(b, 14);
  a ^= c, a -= rotl(c, 11);
  b ^= a, b -= rotl(a, 25);
  c ^= b, c -= rotl(b, 16);
  a ^= c, a -= rotl(c, 4);
  b ^= a, b -= rotl(a, 14);
  c ^= b, c -= rotl(b, 24);
}

// Little-endian word of up to 4 bytes (the tail of the key is zero-padded).
std::uint32_t word(const std::uint8_t* p, size_t n) {
  return static_cast<std::uint32_t>(load_le(p, std::min<size_t>(n, 4)));
}

Status file_error(const std::string& path, ErrorCode code, std::string message) {
  ErrorContext ctx;
  ctx.file = path;
  return Status(code, std::move(message), std::move(ctx));
}

bool read_at(std::fstream& f, std::uint64_t offset, std::uint8_t* out, size_t n) {
  f.seekg(static_cast<std::streamoff>(offset));
  f.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
  return static_cast<size_t>(f.gcount()) == n;
}

}  // namespace

std::uint32_t lookup3_checksum(std::span<const std::uint8_t> bytes, std::uint32_t init) {
  std::uint32_t a, b, c;
  a = b = c = 0xdeadbeefu + static_cast<std::uint32_t>(bytes.size()) + init;
  const std::uint8_t* k = bytes.data();
  size_t n = bytes.size();
  for (; n > 12; n -= 12, k += 12) {
    a += word(k, 4), b += word(k + 4, 4), c += word(k + 8, 4);
    mix(a, b, c);
  }
  if (n == 0) return c;  // only an empty input leaves no tail: lookup3 returns its start
  a += word(k, n);
  if (n > 4) b += word(k + 4, n - 4);
  if (n > 8) c += word(k + 8, n - 8);
  final_mix(a, b, c);
  return c;
}

Status set_superblock_extension_times(const std::string& path, std::uint32_t seconds) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  if (!f)
    return file_error(path, ErrorCode::kIo, "cannot open the archive to set its header times");
  // Superblock version 2/3: signature (8), version, sizes of offsets and lengths, flags,
  // base address, superblock extension address, end-of-file address, root address,
  // checksum; addresses of 8 bytes (the only size HDF5 writes by default).
  std::array<std::uint8_t, 48> sb{};
  static constexpr std::uint8_t kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (!read_at(f, 0, sb.data(), sb.size()) || !std::equal(kSignature, kSignature + 8, sb.begin()) ||
      sb[8] > 3)
    return file_error(path, ErrorCode::kBadStructure,
                      "not an HDF5 file with a superblock at offset 0");
  if (sb[8] < 2) return {};  // versions 0 and 1 have no extension
  if (sb[9] != 8)
    return file_error(path, ErrorCode::kUnsupported, "the HDF5 file's addresses are not 8 bytes");
  const std::uint64_t extension = load_le(sb.data() + 20, 8);
  if (extension == ~std::uint64_t{0}) return {};  // no extension

  // Version 2 object header, chunk 0: "OHDR", version 2, flags, the four times (flag bit
  // 5), the attribute phase change values (bit 4), the chunk's size (1 << (flags & 3)
  // bytes), its messages, then the checksum of everything before it.
  std::array<std::uint8_t, 6 + 16 + 4 + 8> prefix{};  // the longest prefix the flags allow
  if (!read_at(f, extension, prefix.data(), 6) || prefix[0] != 'O' || prefix[1] != 'H' ||
      prefix[2] != 'D' || prefix[3] != 'R' || prefix[4] != 2)
    return file_error(path, ErrorCode::kBadStructure,
                      "the superblock extension is not a version 2 object header");
  const std::uint8_t flags = prefix[5];
  if ((flags & 0x20) == 0) return {};  // no times stored
  const size_t size_at = 6 + 16 + ((flags & 0x10) ? 4 : 0), size_bytes = size_t{1} << (flags & 3);
  if (!read_at(f, extension + 6, prefix.data() + 6, size_at + size_bytes - 6))
    return file_error(path, ErrorCode::kBadStructure,
                      "the superblock extension's header is truncated");
  const std::uint64_t messages = load_le(prefix.data() + size_at, size_bytes);
  constexpr std::uint64_t kMaxHeader = 1 << 20;  // HDF5 writes a few hundred bytes here
  if (messages > kMaxHeader)
    return file_error(path, ErrorCode::kBadStructure,
                      "the superblock extension's header size is implausible");
  std::vector<std::uint8_t> header(size_at + size_bytes + messages + 4);
  if (!read_at(f, extension, header.data(), header.size()))
    return file_error(path, ErrorCode::kBadStructure,
                      "the superblock extension's header is truncated");
  const size_t sealed = header.size() - 4;
  if (lookup3_checksum({header.data(), sealed}) != load_le(header.data() + sealed, 4))
    return file_error(path, ErrorCode::kBadStructure,
                      "the superblock extension's header checksum does not match; left unchanged");
  for (int t = 0; t < 4; ++t) store_le32(header.data() + 6 + 4 * t, seconds);
  store_le32(header.data() + sealed, lookup3_checksum({header.data(), sealed}));
  f.seekp(static_cast<std::streamoff>(extension));
  f.write(reinterpret_cast<const char*>(header.data()),
          static_cast<std::streamsize>(header.size()));
  f.close();
  if (!f)
    return file_error(path, ErrorCode::kIo, "cannot write the superblock extension's header times");
  return {};
}

}  // namespace motionmill::io
