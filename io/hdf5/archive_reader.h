#pragma once
// ArchiveReader: reads a motionmill HDF5 archive (schema v1, layout in archive_writer.h).
// open() checks the root attributes schema="motionmill.archive" and schema_version (a newer
// version is kUnsupported). Every error is a Status with file = archive path and dataset =
// the HDF5 object path, e.g.
//   lib.h5:/clips/walk/local_rotations: error: shape [240,52,4], expected [240,53,4] (skeleton "x")
// Reads never allocate without bound: shapes are checked against the clip's skeleton and
// its frames attribute before any data is read.
// Thread-safety: move-only; one thread at a time (HDF5 serial build).

#include <string>
#include <vector>

#include "engine/skeleton/skeleton.h"
#include "io/hdf5/archive_types.h"
#include "io/hdf5/h5_handle.h"

namespace motionmill::io {

class ArchiveReader {
 public:
  static Result<ArchiveReader> open(const std::string& path);

  ArchiveReader(ArchiveReader&&) noexcept = default;
  ArchiveReader& operator=(ArchiveReader&&) noexcept = default;

  const std::string& path() const { return path_; }

  // Names of the groups under /clips (complete or not), sorted, as open() found them.
  std::vector<std::string> clip_names() const;
  // Names of the groups under /skeletons, sorted, as open() found them.
  std::vector<std::string> skeleton_names() const;

  // /skeletons/<name>; Skeleton::name() is <name>.
  Result<Skeleton> read_skeleton(const std::string& name) const;

  // /clips/<name> with every dataset, shapes checked against its skeleton (attr skeleton)
  // and its frames attribute; the motion passes validate_motion. A clip without a status
  // attribute (its writer was interrupted) is kBadStructure. metrics, metric_series and
  // constraint attrs come back sorted by name; constraints in index order.
  Result<ClipRecord> read_clip(const std::string& name) const;

  // /failures/*, sorted by clip name. Records that cannot be read are returned with the
  // read error as their error text.
  std::vector<FailureRecord> failures() const;

  // A root attribute as text: schema, schema_version (decimal), generator, job_config, created.
  Result<std::string> root_attribute(const std::string& name) const;

 private:
  ArchiveReader() = default;

  std::string path_;
  H5Handle file_;
  // Members of /clips, /skeletons and /failures, sorted, listed by open().
  std::vector<std::string> clip_names_, skeleton_names_, failure_names_;
};

}  // namespace motionmill::io
