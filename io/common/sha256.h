#pragma once
// SHA-256 (FIPS 180-4) of a byte string, as 64 lower-case hex digits. Used for the
// source_sha256 attribute of archived clips (which exact file a clip came from).
// Computed by OpenSSL's libcrypto, which uses the CPU's SHA extensions where present
// (~2 GB/s here, against ~0.2 GB/s for a portable C++ loop that took 10% of a run).
// BVH files are hashed by their reader instead, in step with the parse
// (io/common/sha256_stream.h, the same digest). Thread-safe. Returns an empty string only
// if libcrypto itself fails (out of memory).

#include <string>
#include <string_view>

namespace motionmill::io {

std::string sha256_hex(std::string_view bytes);

}  // namespace motionmill::io
