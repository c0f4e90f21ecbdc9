#pragma once
// ArchiveWriter: writes a motionmill HDF5 archive, schema v1 (DESIGN §7):
//   /            attrs schema="motionmill.archive", schema_version=1 (int32), generator,
//                job_config (TOML text), created (ISO 8601 UTC, "2024-05-01T12:00:00Z")
//   /skeletons/<name>/  names string[J], parents int32[J], offsets float32[J,3],
//                end_sites float32[J,3] (NaN rows where a joint has none), attr up_axis
//   /clips/<clip>/      attrs source, source_sha256, skeleton, fps (float64), frames (int64),
//                length_unit, up_axis, quaternion_layout="wxyz", config_hash, status (LAST);
//                root_translation float32[F,3]; local_rotations float32[F,J,4] as w,x,y,z;
//                translations float32[F,J,3] + translation_animated uint8[J] (only when the
//                motion has joint translations); positions float32[F,J,3] (optional);
//                constraints/<index>_<type>/ (attrs type, joints "a,b", weight, frames
//                int64[2] = [first, last], extra float64 attrs; float32 series datasets);
//                metrics/ (float64 attrs, float32[F] series datasets)
//   /failures/<clip>    attrs source, error
// Strings are variable-length UTF-8 (h5py reads str). Frame datasets are chunked along
// frames (min(F, 1024) rows), with shuffle + deflate(compression) when compression > 0.
//
// Crash safety: everything is written to `path + ".partial"`; after each clip the status
// attribute is written last and the file flushed, so a killed process leaves a partial
// file in which only finished clips say "complete". close() renames the partial file onto
// `path` (atomic on POSIX). An existing `path` is never opened for writing or truncated.
// Destroying a writer without close() leaves the partial file for a later resume.
//
// Thread-safety: move-only; one thread at a time (HDF5 serial build). Nothing here is
// called from the parallel compute stages.

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "engine/skeleton/skeleton.h"
#include "io/hdf5/archive_types.h"
#include "io/hdf5/h5_handle.h"

namespace motionmill::io {

struct ArchiveOptions {
  int compression = 4;     // deflate level 0..9; 0 = no filters
  bool overwrite = false;  // replace an existing `path` (at close) and discard a leftover .partial
  bool resume = false;     // carry over the complete clips of `path` / a leftover `path.partial`
  std::string job_config;  // TOML text of the job (root attr job_config)
  // Root attr generator. The bare default "motionmill" gets the library version appended.
  std::string generator = "motionmill";
  // Written on every clip whose ClipRecord::config_hash is empty; resume carries only clips
  // whose config_hash equals this one.
  std::string config_hash;
};

class ArchiveWriter {
 public:
  // Creates `path + ".partial"` (H5F_ACC_EXCL: never truncates). Rejects compression outside
  // 0..9, an existing `path` or a leftover `path.partial` unless overwrite or resume.
  // resume: the clips that are complete (status "complete" and the same config_hash) in a
  // leftover `path.partial` (from a killed run) or in `path` are copied into the new file
  // (H5Ocopy of the clip group and of its skeleton) and listed by completed_clips();
  // incomplete clips and failures are not carried (they are redone). A file HDF5 cannot
  // open is ignored with a warning.
  static Result<ArchiveWriter> create(const std::string& path, const ArchiveOptions& options);

  ArchiveWriter(ArchiveWriter&&) noexcept = default;
  ArchiveWriter& operator=(ArchiveWriter&&) noexcept = default;
  ~ArchiveWriter() = default;  // without close(): HDF5 handles closed, .partial kept

  // Clips carried over by resume; write_clip refuses these names.
  const std::set<std::string>& completed_clips() const { return completed_; }

  // Writes /skeletons/<name> once. Writing the same name again is a no-op when the
  // skeleton is equal (as stored: float32 offsets), an error when it differs.
  Status write_skeleton(const std::string& name, const Skeleton& skeleton);

  // Writes /clips/<clip.name>. Checks first, naming the clip: the skeleton was written (or
  // carried), validate_motion against it (sizes, finite, unit quaternions), F > 0,
  // positions [F*J] or empty, metric series [F], names usable in HDF5 and not duplicated,
  // constraint spans first <= last, joint names without ','. A clip name already in the
  // archive is refused. On an HDF5 failure the half-written group is unlinked. The status
  // attribute is written last, then the file is flushed.
  Status write_clip(const ClipRecord& clip);

  // Writes /failures/<clip> (replacing an earlier failure of that clip), then flushes.
  Status write_failure(const FailureRecord& failure);

  // Flushes, closes and renames `path.partial` onto `path`. Every later call fails.
  Status close();

  // Test-only: closes the HDF5 file without renaming, as a killed process would leave it
  // (after its last flush).
  void abandon() { file_.reset(); }

  // Non-fatal notes (ignored resume sources, clips redone because their config changed).
  std::vector<std::string> warnings() const { return warnings_; }

  const std::string& path() const { return path_; }
  std::string partial_path() const { return path_ + ".partial"; }

 private:
  ArchiveWriter() = default;
  Status check_open(const std::string& object) const;
  Status carry_over(const std::string& source_path);
  Status write_clip_contents(hid_t group, const ClipRecord& clip, const Skeleton& skeleton);

  std::string path_;
  ArchiveOptions options_;
  H5Handle file_;
  bool closed_ = false;
  std::uint32_t header_seconds_ = 0;  // the created time, for set_superblock_extension_times
  std::set<std::string> completed_;
  std::set<std::string> clips_in_file_;
  std::map<std::string, Skeleton> skeletons_;
  std::vector<std::string> warnings_;
};

}  // namespace motionmill::io
