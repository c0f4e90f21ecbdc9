#pragma once
// BVH reader: HIERARCHY + MOTION text -> Skeleton + Motion (DESIGN §8, §10 "BVH semantics").
//
// What a read gives:
//   skeleton   joints in file order (parents first), offsets = the OFFSET lines (rest pose, file
//              units), End Sites kept (JointDesc::end_site), names trimmed of surrounding
//              whitespace, name = file stem, up axis = guess_clip_up_axis() (io/bvh/bvh_up_axis.h:
//              guess_up_axis() voted over posed frames, the rest pose breaking ties).
//   motion     fps = 1 / frame_time; rotations: the declared Euler channels (degrees in the
//              file) composed intrinsically in declared order, as unit quaternions; joints
//              without rotation channels get identity.
//              root_translations[f] = the root's position channels (missing components from
//              its OFFSET; the OFFSET itself when it has none): channels REPLACE the OFFSET.
//              Non-root position channels: a joint's translation is animated when it differs
//              from its OFFSET in some frame by more than translation_tolerance x the rest
//              pose's size (below that it is the exporter's rounding: files that write every
//              joint's OFFSET into its channels print them with other digits or recompute them
//              per frame, and the joint keeps its OFFSET). When some joint is animated,
//              joint_translations [F * J] is filled (its channels for an animated joint, the
//              OFFSET for every other; the root's entry repeats root_translations[f]) and
//              translation_animated[j] = 1 for the animated non-root joints (root: 0, its
//              motion is root_translations). When none is, both stay empty.
//   channels   [J] the CHANNELS declarations, so a writer can reproduce the layout.
//   frame_time the "Frame Time:" value exactly as parsed (no rounding).
//   warnings   "path:line: warning: ..." for tolerated defects (more rows than Frames says:
//              the first Frames rows are read; a second End Site in one joint: the first kept).
//
// Accepted syntax: any whitespace (spaces, tabs, CRLF or LF, a missing final newline, a UTF-8
// BOM), keywords in any case, OFFSET/CHANNELS in either order, joints with 0 channels, any
// subset of the six channels in any order, numbers as std::from_chars reads them (".5",
// "1e-005", "-0") plus an optional leading '+'. One MOTION row = one line; blank lines between
// rows are skipped (unless no joint has channels: then every line is a frame).
//
// Rejected, as one Status "PATH:LINE[:COL]: error: [frame F, ][joint "X": ]message": missing
// HIERARCHY / ROOT / MOTION / Frames / Frame Time, unbalanced braces, a joint without OFFSET,
// an empty or duplicate joint name, a second ROOT, unknown channel names, a channel declared
// twice, a CHANNELS count that does not match its names, non-numbers, NaN/Inf and out-of-range
// numbers (OFFSETs and position channels beyond max_abs_translation too), a Frame Time without
// its value on its line, a row with too few or too many values (the line and both counts), fewer rows than
// Frames says (the line where the data ends), a negative or non-integral frame count, a zero,
// negative or non-finite frame time, more than max_joints joints or max_frames frames, and
// frames x joints above max_frame_joints (memory bound). Allocation is bounded by the input:
// frame storage is reserved for at most the rows the remaining bytes can hold.
// Never throws; thread-safe (no shared state). MOTION blocks of parallel_min_bytes or more are
// parsed with tbb::parallel_for in the caller's arena (same bits and messages at any thread
// count; files with lone-CR line ends stay serial).

#include <string>
#include <string_view>
#include <vector>

#include "engine/core/result.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/measure.h"
#include "engine/skeleton/skeleton.h"
#include "io/bvh/bvh_channels.h"

namespace motionmill::io {

struct BvhReadOptions {
  long long max_frames = 50'000'000;
  int max_joints = 100'000;
  // Frames x joints (each costs a quaternion, 32 bytes): 250M is 8 GB of rotations.
  long long max_frame_joints = 250'000'000;
  // Treat position channels of non-root joints as absent (their values are still checked and
  // kept in `channels`). For files that store world positions there, such as the
  // nonstd_cmu_asf_* fixtures; off by default (standard semantics).
  bool ignore_non_root_positions = false;
  // Largest |value| of an OFFSET (joint or End Site) or of a position channel, in file units.
  // Larger ones are rejected as out of range: motionmill stores positions as float32 (finite
  // only below 3.4e38, and a sum of a few such offsets overflows sooner), and no capture holds a
  // billion file units (1000 km in millimetres). Rotation channels have no such bound.
  double max_abs_translation = 1e9;
  // Non-root position channels within this fraction of the rest pose's size (the largest
  // extent of its joints' box) of their OFFSET in every frame are rounding, not motion: the
  // joint keeps its OFFSET (see "motion" above). 1e-4 is 0.17 mm on a 1.7 m body; 0 = exact.
  double translation_tolerance = 1e-4;
  // MOTION blocks of at least this many bytes are parsed on all cores (tbb::parallel_for over
  // line-aligned chunks; same Motion bits and same error messages as the serial path, which
  // smaller blocks take: below ~4 MB the thread start-up is not worth it).
  long long parallel_min_bytes = 4LL << 20;
  // Also hash the whole text (BvhData::sha256), in step with the serial parse of its rows
  // (io/common/sha256_stream.h) or beside a parallel one. The parse is the same either way.
  bool hash_sha256 = false;
};

struct BvhData {
  Skeleton skeleton;
  Motion motion;
  std::vector<BvhJointChannels> channels;  // [J]
  double frame_time = 0;                   // seconds, exactly as written
  std::vector<std::string> warnings;       // "path:line: warning: ..."
  UpAxisGuess up;                          // the guess the skeleton's up axis was set from
  std::string sha256;                      // of the whole text (hash_sha256), 64 hex digits
};

// `path_for_messages` names the text in messages (and gives the skeleton name: its stem).
Result<BvhData> parse_bvh(std::string_view text, const std::string& path_for_messages,
                          const BvhReadOptions& options = {});

// Reads the whole file into one buffer (io/common/text_file.h) and parses it.
Result<BvhData> read_bvh(const std::string& path, const BvhReadOptions& options = {});

}  // namespace motionmill::io
