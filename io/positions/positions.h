#pragma once
// Joint-position readers (DESIGN §2 io/, Algorithm 1 input): per-frame world positions of
// J joints from .npy or .csv files, for reference recovery.
//
// NPY (NumPy format 1.0/2.0/3.0): dtype '<f4' or '<f8' (little-endian float32/float64),
// fortran_order False, shape (F, J, 3) or (F, J*3). Rejected: other dtypes or byte
// orders, Fortran order, other ranks, a last dimension that is not 3 (or, for rank 2, not
// a multiple of 3), zero frames or joints, a data size that differs from the header's
// shape (the shape is checked against the file size before anything is allocated).
//
// CSV: one row per frame with J*3 numbers separated by commas (spaces/tabs around them
// are ignored; blank lines and lines starting with '#' are skipped; CRLF is fine). An
// optional first row of names: columns "Hips_x,Hips_y,Hips_z,..." (also "Hips.x",
// "Hips:x"; x/y/z in that order, either case) fill joint_names. Rejected with
// file:line:column: a field that is not a number (`expected a number, got "abc"`), a row
// with another number of values (`row has 50 values, expected 51`), a value count that is
// not a multiple of 3, a header whose columns are not named that way, no data rows.
//
// Both: NaN and Inf are rejected naming the frame and joint (npy) or line and column
// (csv), and so are values beyond kMaxAbsPosition. Positions are in the file's own units.
// Thread-safety: pure functions.

#include <string>
#include <vector>

#include "engine/core/result.h"
#include "engine/core/types.h"

namespace motionmill::io {

// The BVH reader's bound on translations (BvhReadOptions::max_abs_translation): beyond it,
// bone vectors lose their digits or overflow (a 1e222 coordinate gave NaN rotations).
inline constexpr double kMaxAbsPosition = 1e9;

struct PositionsData {
  long long num_frames = 0;
  int num_joints = 0;
  std::vector<Vec3> positions;  // frame-major: positions[frame * num_joints + joint]
  std::vector<std::string> joint_names;  // from a CSV header, else empty
};

Result<PositionsData> read_npy(const std::string& path);
Result<PositionsData> read_csv(const std::string& path);
// In-memory variants (the path is used for messages only).
Result<PositionsData> parse_npy(std::string_view bytes, const std::string& path_for_messages);
Result<PositionsData> parse_csv(std::string_view text, const std::string& path_for_messages);

// By extension (.npy or .csv, any case). `expected_joints` >= 0: the file must hold that
// many joints (a [F, J*3] array or CSV row is split into J joints of x, y, z); -1 = any.
Result<PositionsData> read_positions(const std::string& path, int expected_joints = -1);

}  // namespace motionmill::io
