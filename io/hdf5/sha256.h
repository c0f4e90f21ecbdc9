#pragma once
// SHA-256 (FIPS 180-4) of a byte string, as 64 lower-case hex digits. Used for the
// source_sha256 attribute of archived clips (which exact file a clip came from).

#include <string>
#include <string_view>

namespace motionmill::io {

std::string sha256_hex(std::string_view bytes);

}  // namespace motionmill::io
