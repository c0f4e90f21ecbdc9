// libFuzzer entry: parse_bvh must never crash, hang or allocate without bound on any input.
// Limits are lowered so that a 64 KB input cannot ask for gigabytes legitimately.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "io/bvh/bvh_reader.h"
#include "io/bvh/bvh_writer.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  motionmill::io::BvhReadOptions options;
  options.max_frames = 1'000'000;
  options.max_joints = 10'000;
  options.max_frame_joints = 4'000'000;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  motionmill::Result<motionmill::io::BvhData> r = motionmill::io::parse_bvh(text, "fuzz.bvh", options);
  if (r.ok() && r->motion.num_frames() <= 64) {
    // Whatever parses must format and parse again.
    const std::string out = motionmill::io::format_bvh(r->skeleton, r->motion, r->channels);
    motionmill::Result<motionmill::io::BvhData> again = motionmill::io::parse_bvh(out, "fuzz_out.bvh", options);
    if (!again.ok() || again->skeleton.num_joints() != r->skeleton.num_joints() ||
        again->motion.num_frames() != r->motion.num_frames())
      __builtin_trap();
  } else if (!r.ok()) {
    (void)r.status().to_string();
  }
  return 0;
}
