#include "io/hdf5/archive_writer.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <system_error>

#include "io/hdf5/archive_schema.h"
#include "io/hdf5/h5_io.h"
#include "io/hdf5/header_times.h"

#ifndef MOTIONMILL_VERSION
#define MOTIONMILL_VERSION "(version unknown)"
#endif

namespace motionmill::io {

namespace {

namespace fs = std::filesystem;

Status io_error(const std::string& path, std::string message) {
  ErrorContext ctx;
  ctx.file = path;
  return Status(ErrorCode::kIo, std::move(message), std::move(ctx));
}

// The object path names the clip, so the context carries no separate clip name (the
// message would say it twice).
Status clip_error(ErrorCode code, const h5::Where& where, std::string message) {
  return h5::archive_error(code, where, std::move(message));
}

// The archive's `created` time: now, or SOURCE_DATE_EPOCH (whole seconds since 1970, the
// reproducible-builds convention) when that is set, so that a rerun of a job can give a
// byte-identical archive. A malformed value is an error, as that convention asks.
Result<std::time_t> created_time() {
  std::time_t when = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH"); epoch != nullptr) {
    long long seconds = -1;
    const char* end = epoch + std::strlen(epoch);
    const auto [ptr, ec] = std::from_chars(epoch, end, seconds);
    constexpr long long kYear9999End = 253402300799;  // what "%Y-..." can print in 4 digits
    if (ec != std::errc() || ptr != end || ptr == epoch || seconds < 0 || seconds > kYear9999End)
      return Status(ErrorCode::kInvalidArgument, std::string("SOURCE_DATE_EPOCH is '") + epoch +
                                                     "', expected whole seconds since 1970 (0.." +
                                                     std::to_string(kYear9999End) + ")");
    when = static_cast<std::time_t>(seconds);
  }
  return when;
}

std::string utc_iso8601(std::time_t when) {
  std::tm tm{};
  gmtime_r(&when, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool file_exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec);
}

// HDF5 1.10's file format (h5py and h5dump on HDF5 >= 1.10, i.e. since 2016, read it)
// with paged file space and a 1 MiB page buffer, and STRONG close, so closing the file
// closes everything in it and the rename that follows sees a finished file.
// - Pages: metadata and small datasets reach the disk a whole 16 KiB page at a time. The
//   e2e contacts job (148 constraint groups per clip: a group, six attributes and a
//   residual dataset each) wrote in 138,102 pwrite calls before, 8,231 now; a standalone
//   program writing 29,600 such groups took 42 us a group instead of 52. 16 KiB pages
//   measured as fast as 64 KiB ones and pad the large chunks (which start on a page) less:
//   the e2e library's archive grows 1% (3% compressed), its contacts archive shrinks 5%.
// - The superblock stays version 2 (the fapl's low bound 1.8): a version 3 superblock
//   marks the file "open for write" until it is closed, so the partial archive of a killed
//   job could not be opened (by h5py, or by resume) without h5clear. Objects are made in
//   the 1.10 format (use_v110_objects): a residual of one chunk keeps its chunk's address
//   in its layout message instead of a 2 KiB B-tree node (the groups' file 26 MB, not 88).
// - A fixed 64 KiB metadata cache: every clip is flushed when written, so a larger cache
//   keeps nothing a later clip needs, and it measured slower (with pages, 44 us a group
//   with 256 KiB, 65 with 4 MiB).
// The superblock extension that holds the page settings carries HDF5's wall-clock times;
// close() sets them to the created time (header_times.h).
constexpr size_t kFilePageBytes = 16 * 1024;
constexpr size_t kPageBufferBytes = 1024 * 1024;

bool use_v110_objects(hid_t file) { return H5Fset_libver_bounds(file, H5F_LIBVER_V110, H5F_LIBVER_V110) >= 0; }

H5Handle file_creation_plist() {
  H5Handle fcpl = h5::untimed_create_plist(H5P_FILE_CREATE);
  if (!fcpl || H5Pset_file_space_strategy(fcpl.get(), H5F_FSPACE_STRATEGY_PAGE, false, 1) < 0 ||
      H5Pset_file_space_page_size(fcpl.get(), kFilePageBytes) < 0)
    return H5Handle();
  return fcpl;
}

H5Handle file_access_plist() {
  H5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Kind::kPlist);
  if (!fapl) return fapl;
  if (H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V110) < 0 ||
      H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0 ||
      H5Pset_page_buffer_size(fapl.get(), kPageBufferBytes, 0, 0) < 0)
    return H5Handle();
  H5AC_cache_config_t mdc;
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl.get(), &mdc) < 0) return H5Handle();
  mdc.set_initial_size = true;
  mdc.initial_size = 64 * 1024;
  mdc.max_size = 64 * 1024;
  mdc.min_size = 32 * 1024;
  mdc.incr_mode = H5C_incr__off;
  mdc.flash_incr_mode = H5C_flash_incr__off;
  mdc.decr_mode = H5C_decr__off;
  if (H5Pset_mdc_config(fapl.get(), &mdc) < 0) return H5Handle();
  return fapl;
}

// The first frame of a motion dataset whose float32 form is not finite: a double beyond
// float32's range (3.4e38) becomes inf, which must not reach an archive that says
// "complete". Noted by the chunk tasks that fill the dataset, possibly in parallel.
class FloatRangeCheck {
 public:
  // Notes frame `first + i / floats_per_row` for the first non-finite out[i], if any.
  void scan(const float* out, size_t count, hsize_t first, size_t floats_per_row) {
    constexpr std::uint32_t kExponent = 0x7f800000u;  // all ones: inf or NaN
    // The largest exponent field (a max reduction, which vectorises): all ones somewhere?
    std::uint32_t top = 0;
    for (size_t i = 0; i < count; ++i) top = std::max(top, std::bit_cast<std::uint32_t>(out[i]) & kExponent);
    if (top != kExponent) return;
    size_t i = 0;
    while ((std::bit_cast<std::uint32_t>(out[i]) & kExponent) != kExponent) ++i;
    const auto frame = static_cast<long long>(first + i / floats_per_row);
    long long seen = first_bad_.load();
    while ((seen < 0 || frame < seen) && !first_bad_.compare_exchange_weak(seen, frame)) {
    }
  }
  Status status(const h5::Where& where) const {
    const long long frame = first_bad_.load();
    if (frame < 0) return {};
    return clip_error(ErrorCode::kNumeric, where,
                      "frame " + std::to_string(frame) +
                          ": a value is beyond float32's range (|x| > 3.4e38): it would be stored as inf");
  }

 private:
  std::atomic<long long> first_bad_{-1};
};

// Rows of a [frames x per_row] array of vectors as float32 x, y, z (one chunk at a time).
h5::RowFill vec3_rows(std::span<const Vec3> values, size_t per_row, FloatRangeCheck& range) {
  return [values, per_row, &range](hsize_t first, hsize_t rows, float* out) {
    const std::span<const Vec3> part =
        values.subspan(static_cast<size_t>(first) * per_row, static_cast<size_t>(rows) * per_row);
    for (size_t i = 0; i < part.size(); ++i)
      for (int k = 0; k < 3; ++k) out[3 * i + static_cast<size_t>(k)] = static_cast<float>(part[i][k]);
    range.scan(out, 3 * part.size(), first, 3 * per_row);
  };
}

// Rows of a [frames x joints] array of quaternions as float32 w, x, y, z (Eigen keeps
// x, y, z, w in memory; the archive layout is w, x, y, z). Unit quaternions cannot leave
// float32's range: no check.
h5::RowFill quat_rows(std::span<const Quat> values, size_t per_row) {
  return [values, per_row](hsize_t first, hsize_t rows, float* out) {
    const std::span<const Quat> part =
        values.subspan(static_cast<size_t>(first) * per_row, static_cast<size_t>(rows) * per_row);
    for (size_t i = 0; i < part.size(); ++i) {
      const Quat& q = part[i];
      out[4 * i] = static_cast<float>(q.w());
      out[4 * i + 1] = static_cast<float>(q.x());
      out[4 * i + 2] = static_cast<float>(q.y());
      out[4 * i + 3] = static_cast<float>(q.z());
    }
  };
}

// A [frames x per_row] array of vectors written as float32, refused (before the clip's
// status is written) when a value does not fit.
Status write_vec3_dataset(hid_t g, const char* name, std::span<const hsize_t> dims, std::span<const Vec3> values,
                          size_t per_row, int level, const h5::Where& where) {
  FloatRangeCheck range;
  MOTIONMILL_RETURN_IF_ERROR(h5::write_f32_rows(g, name, dims, vec3_rows(values, per_row, range), level, where));
  return range.status(where);
}

std::string join_joints(const std::vector<std::string>& joints) {
  std::string out;
  for (size_t i = 0; i < joints.size(); ++i) out += (i > 0 ? "," : "") + joints[i];
  return out;
}

// Names that will become HDF5 links or attributes under one parent: usable and unique.
template <class Pairs>
Status check_names(const Pairs& pairs, const std::set<std::string>& reserved, const h5::Where& where,
                   const char* what) {
  std::set<std::string> seen;
  for (const auto& [name, value] : pairs) {
    (void)value;
    Status s = h5::check_component_name(name, where, what);
    if (!s.ok()) return s;
    if (reserved.count(name) > 0)
      return clip_error(ErrorCode::kInvalidArgument, where,
                        std::string(what) + " name \"" + name + "\" is reserved by the schema");
    if (!seen.insert(name).second)
      return clip_error(ErrorCode::kInvalidArgument, where, std::string(what) + " \"" + name + "\" given twice");
  }
  return {};
}

Status validate_clip(const ClipRecord& clip, const Skeleton& skeleton, const h5::Where& where) {
  Status motion_status = validate_motion(skeleton, clip.motion);
  if (!motion_status.ok()) {
    motion_status.context().file = where.file;
    motion_status.context().dataset = where.object;
    return motion_status;
  }
  const long long frames = clip.motion.num_frames();
  const size_t count = static_cast<size_t>(frames) * static_cast<size_t>(skeleton.num_joints());
  if (frames <= 0) return clip_error(ErrorCode::kInvalidArgument, where, "clip has no frames");
  if (!clip.positions.empty() && clip.positions.size() != count)
    return clip_error(ErrorCode::kInvalidArgument, where.child("positions"),
                      "positions has " + std::to_string(clip.positions.size()) + " entries, expected " +
                          std::to_string(count) + " (frames x joints) or none");
  if (clip.status.empty()) return clip_error(ErrorCode::kInvalidArgument, where, "status is empty");
  // Groups keep their attributes compact (see h5::create_group); a few slots stay free for
  // the schema's own attributes.
  constexpr size_t kMaxUserAttributes = h5::kMaxCompactAttributes - 24;
  if (clip.metrics.size() > kMaxUserAttributes)
    return clip_error(ErrorCode::kInvalidArgument, where.child("metrics"),
                      std::to_string(clip.metrics.size()) + " metrics attributes, at most " +
                          std::to_string(kMaxUserAttributes));
  MOTIONMILL_RETURN_IF_ERROR(check_names(clip.metrics, {}, where.child("metrics"), "metric"));
  MOTIONMILL_RETURN_IF_ERROR(check_names(clip.metric_series, {}, where.child("metrics"), "metric series"));
  for (const auto& [metric, series] : clip.metric_series) {
    if (static_cast<long long>(series.size()) != frames)
      return clip_error(ErrorCode::kInvalidArgument, where.child("metrics/" + metric),
                        "series has " + std::to_string(series.size()) + " values, expected " +
                            std::to_string(frames) + " (one per frame)");
  }
  for (size_t i = 0; i < clip.constraints.size(); ++i) {
    const ConstraintRecord& c = clip.constraints[i];
    const h5::Where at = where.child("constraints/" + std::to_string(i) + "_" + c.type);
    Status s = h5::check_component_name(c.type, at, "constraint type");
    if (!s.ok()) return s;
    if (c.first > c.last)
      return clip_error(ErrorCode::kInvalidArgument, at,
                        "frame span [" + std::to_string(c.first) + ", " + std::to_string(c.last) +
                            "] has first > last");
    for (const std::string& joint : c.joints) {
      if (joint.empty() || joint.find(',') != std::string::npos)
        return clip_error(ErrorCode::kInvalidArgument, at,
                          "joint name \"" + joint + "\" cannot be stored (empty or containing ',')");
    }
    if (c.attrs.size() > kMaxUserAttributes)
      return clip_error(ErrorCode::kInvalidArgument, at,
                        std::to_string(c.attrs.size()) + " attributes, at most " + std::to_string(kMaxUserAttributes));
    MOTIONMILL_RETURN_IF_ERROR(check_names(c.attrs, {"type", "joints", "weight", "frames"}, at, "attribute"));
    MOTIONMILL_RETURN_IF_ERROR(check_names(c.series, {}, at, "series"));
  }
  return {};
}

}  // namespace

Result<ArchiveWriter> ArchiveWriter::create(const std::string& path, const ArchiveOptions& options) {
  h5::disable_auto_error_printing();
  const h5::Where root{path, "/"};
  if (options.compression < 0 || options.compression > 9)
    return h5::archive_error(ErrorCode::kInvalidArgument, root,
                             "compression " + std::to_string(options.compression) + " is not a deflate level 0..9");
  if (options.compression > 0 &&
      (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0 || H5Zfilter_avail(H5Z_FILTER_SHUFFLE) <= 0))
    return h5::archive_error(ErrorCode::kUnsupported, root,
                             "this HDF5 library has no deflate/shuffle filter; use compression 0");
  const std::string partial = path + ".partial";
  const bool have_final = file_exists(path);
  const bool have_partial = file_exists(partial);
  if (have_final && !options.overwrite && !options.resume)
    return io_error(path, "archive already exists; refusing to replace it (use overwrite to replace it, "
                          "or resume to keep its complete clips)");
  if (have_partial && !options.overwrite && !options.resume)
    return io_error(partial, "leftover partial archive from an interrupted run; use resume to continue it, "
                             "or overwrite to discard it");

  ArchiveWriter writer;
  writer.path_ = path;
  writer.options_ = options;
  H5Handle fapl = file_access_plist();
  if (!fapl) return h5::hdf5_error(root, "cannot make a file access property list");

  // Before anything on disk changes: a malformed SOURCE_DATE_EPOCH stops here.
  MOTIONMILL_ASSIGN_OR_RETURN(const std::time_t created_at, created_time());
  const std::string created = utc_iso8601(created_at);
  // HDF5's header times are 32-bit (they end in 2106; SOURCE_DATE_EPOCH may go further).
  writer.header_seconds_ = static_cast<std::uint32_t>(
      std::clamp<std::time_t>(created_at, 0, std::numeric_limits<std::uint32_t>::max()));
  // With resume the new file is assembled under a scratch name and only then moved onto
  // path.partial, so a leftover partial stays intact until its clips are safely copied.
  const std::string target = options.resume ? path + ".partial.tmp" : partial;
  std::error_code ec;
  if (options.resume) fs::remove(target, ec);  // our own scratch file from an earlier crash
  if (!options.resume && have_partial) {
    fs::remove(partial, ec);  // overwrite: a leftover partial is discarded
    if (ec) return io_error(partial, "cannot remove leftover partial archive: " + ec.message());
  }
  H5Handle fcpl = file_creation_plist();
  if (!fcpl) return h5::hdf5_error({target, "/"}, "cannot make a file creation property list");
  writer.file_ = H5Handle(H5Fcreate(target.c_str(), H5F_ACC_EXCL, fcpl.get(), fapl.get()), H5Kind::kFile);
  if (!writer.file_ || !use_v110_objects(writer.file_.get()))
    return h5::hdf5_error({target, "/"}, "cannot create archive");
  const hid_t file = writer.file_.get();
  const h5::Where troot{target, "/"};
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(file, "schema", schema::kSchemaName, troot));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_int32(file, "schema_version", schema::kSchemaVersion, troot));
  const std::string generator =
      options.generator == "motionmill" ? options.generator + " " + MOTIONMILL_VERSION : options.generator;
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(file, "generator", generator, troot));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(file, "job_config", options.job_config, troot));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(file, "created", created, troot));
  for (const char* group : {"skeletons", "clips", "failures"}) {
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle g, h5::create_group(file, group, troot.child(group)));
  }

  if (options.resume) {
    // The leftover partial is the newer of the two (a rerun that was killed); clips found
    // there win over the same clips in the finished archive.
    for (const std::string& source : {partial, path}) {
      if (!file_exists(source)) continue;
      Status s = writer.carry_over(source);
      if (!s.ok()) {
        writer.file_.reset();
        fs::remove(target, ec);
        return s;
      }
    }
    if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) return h5::hdf5_error(troot, "cannot flush archive");
    if (writer.file_.close() < 0) return h5::hdf5_error(troot, "cannot close archive");
    fs::rename(target, partial, ec);
    if (ec) return io_error(partial, "cannot move " + target + " into place: " + ec.message());
    writer.file_ = H5Handle(H5Fopen(partial.c_str(), H5F_ACC_RDWR, fapl.get()), H5Kind::kFile);
    if (!writer.file_ || !use_v110_objects(writer.file_.get()))
      return h5::hdf5_error({partial, "/"}, "cannot reopen archive");
  } else if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) {
    return h5::hdf5_error(troot, "cannot flush archive");
  }
  return writer;
}

Status ArchiveWriter::carry_over(const std::string& source_path) {
  H5Handle source(H5Fopen(source_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
  if (!source) {
    warnings_.push_back(h5::hdf5_error({source_path, "/"}, "ignored for resume: cannot open").to_string());
    return {};
  }
  if (Status s = schema::check_schema(source.get(), source_path); !s.ok()) {
    warnings_.push_back(s.to_string() + " (ignored for resume)");
    return {};
  }
  const h5::Where clips_where{source_path, "/clips"};
  if (!h5::link_exists(source.get(), "clips")) return {};
  // A kill -9 that lands while HDF5 writes metadata (in stress runs, during a clip's flush)
  // can leave /clips unreadable (bad checksum): then its clips are redone rather than the
  // job refused.
  Result<H5Handle> clips = h5::open_group(source.get(), "clips", clips_where);
  Result<std::vector<std::string>> listed =
      clips.ok() ? h5::child_names(clips->get(), clips_where) : Result<std::vector<std::string>>(clips.status());
  if (!listed.ok()) {
    warnings_.push_back(listed.status().to_string() + " (damaged by the interruption? its clips are redone)");
    return {};
  }
  const std::vector<std::string>& names = *listed;
  const hid_t dest = file_.get();
  for (const std::string& name : names) {
    if (completed_.count(name) > 0) continue;
    const h5::Where at = clips_where.child(name);
    Result<H5Handle> group = h5::open_group(clips->get(), name, at);
    if (!group.ok()) {
      warnings_.push_back(group.status().to_string() + " (redone)");
      continue;
    }
    const hid_t g = group->get();
    // A clip without status was being written when the process died: redo it.
    if (!h5::has_attr(g, "status")) continue;
    Result<std::string> status = h5::read_attr_string(g, "status", at);
    if (!status.ok() || *status != schema::kStatusComplete) continue;
    Result<std::string> hash = h5::has_attr(g, "config_hash") ? h5::read_attr_string(g, "config_hash", at)
                                                               : Result<std::string>(std::string());
    if (!hash.ok() || *hash != options_.config_hash) {
      warnings_.push_back(source_path + ":" + at.object + ": config hash differs from this job's; clip redone");
      continue;
    }
    Result<std::string> skeleton_name = h5::read_attr_string(g, "skeleton", at);
    if (!skeleton_name.ok()) {
      warnings_.push_back(skeleton_name.status().to_string() + " (clip redone)");
      continue;
    }
    Result<Skeleton> skeleton = schema::read_skeleton_group(source.get(), source_path, *skeleton_name);
    if (!skeleton.ok()) {
      warnings_.push_back(skeleton.status().to_string() + " (clip \"" + name + "\" redone)");
      continue;
    }
    const auto known = skeletons_.find(*skeleton_name);
    if (known != skeletons_.end()) {
      if (!schema::same_stored_skeleton(known->second, *skeleton)) {
        warnings_.push_back(source_path + ":/skeletons/" + *skeleton_name +
                            ": differs from the skeleton of that name already carried over; clip \"" + name +
                            "\" redone");
        continue;
      }
    } else {
      const std::string skeleton_path = "skeletons/" + *skeleton_name;
      if (H5Ocopy(source.get(), skeleton_path.c_str(), dest, skeleton_path.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) {
        H5Ldelete(dest, skeleton_path.c_str(), H5P_DEFAULT);  // whatever part of it was copied
        warnings_.push_back(h5::hdf5_error({source_path, "/" + skeleton_path}, "cannot copy skeleton").to_string() +
                            " (clip \"" + name + "\" redone)");
        continue;
      }
      skeletons_.emplace(*skeleton_name, std::move(skeleton).value());
    }
    Result<bool> dense = h5::has_dense_attributes(g, at);
    if (!dense.ok() || *dense) {
      warnings_.push_back(source_path + ":" + at.object +
                          ": attributes in dense storage cannot be copied safely by this HDF5; clip redone");
      continue;
    }
    const std::string clip_path = "clips/" + name;
    if (H5Ocopy(source.get(), clip_path.c_str(), dest, clip_path.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) {
      H5Ldelete(dest, clip_path.c_str(), H5P_DEFAULT);  // whatever part of it was copied
      warnings_.push_back(h5::hdf5_error({source_path, at.object}, "cannot copy clip").to_string() + " (redone)");
      continue;
    }
    completed_.insert(name);
    clips_in_file_.insert(name);
  }
  return {};
}

Status ArchiveWriter::check_open(const std::string& object) const {
  if (file_.valid()) return {};
  return h5::archive_error(ErrorCode::kInvalidArgument, {path_, object},
                           closed_ ? "archive writer is already closed" : "archive writer is not open");
}

Status ArchiveWriter::write_skeleton(const std::string& name, const Skeleton& skeleton) {
  const h5::Where where{path_, "/skeletons/" + name};
  MOTIONMILL_RETURN_IF_ERROR(check_open(where.object));
  MOTIONMILL_RETURN_IF_ERROR(h5::check_component_name(name, where, "skeleton"));
  if (skeleton.num_joints() == 0)
    return h5::archive_error(ErrorCode::kInvalidArgument, where, "skeleton has no joints");
  const auto known = skeletons_.find(name);
  if (known != skeletons_.end()) {
    if (schema::same_stored_skeleton(known->second, skeleton)) return {};
    return h5::archive_error(ErrorCode::kInvalidArgument, where,
                             "a different skeleton of this name is already in the archive");
  }
  const auto num_joints = static_cast<size_t>(skeleton.num_joints());
  std::vector<std::string> names(skeleton.names().begin(), skeleton.names().end());
  std::vector<std::int32_t> parents(skeleton.parents().begin(), skeleton.parents().end());
  std::vector<float> offsets, end_sites;
  offsets.reserve(num_joints * 3);
  end_sites.reserve(num_joints * 3);
  for (JointIndex j = 0; j < skeleton.num_joints(); ++j) {
    const std::optional<Vec3>& end = skeleton.end_site(j);
    for (int k = 0; k < 3; ++k) {
      offsets.push_back(static_cast<float>(skeleton.offset(j)[k]));
      end_sites.push_back(end ? static_cast<float>((*end)[k]) : std::numeric_limits<float>::quiet_NaN());
    }
  }
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle group, h5::create_group(file_.get(), "skeletons/" + name, where));
  const hid_t g = group.get();
  const hsize_t rows[2] = {num_joints, 3};
  Status s = h5::write_strings(g, "names", names, where.child("names"));
  if (s.ok()) s = h5::write_i32(g, "parents", parents, where.child("parents"));
  if (s.ok()) s = h5::write_f32(g, "offsets", rows, offsets.data(), -1, where.child("offsets"));
  if (s.ok()) s = h5::write_f32(g, "end_sites", rows, end_sites.data(), -1, where.child("end_sites"));
  if (s.ok()) s = h5::write_attr_string(g, "up_axis", schema::axis_name(skeleton.up_axis()), where);
  group.reset();
  if (!s.ok()) {
    H5Ldelete(file_.get(), ("skeletons/" + name).c_str(), H5P_DEFAULT);
    return s;
  }
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) return h5::hdf5_error(where, "cannot flush archive");
  skeletons_.emplace(name, skeleton);
  return {};
}

Status ArchiveWriter::write_clip_contents(hid_t g, const ClipRecord& clip, const Skeleton& skeleton) {
  const h5::Where where{path_, "/clips/" + clip.name};
  const Motion& motion = clip.motion;
  const auto frames = static_cast<hsize_t>(motion.num_frames());
  const auto num_joints = static_cast<hsize_t>(skeleton.num_joints());
  const int level = options_.compression;
  const std::string& config_hash = clip.config_hash.empty() ? options_.config_hash : clip.config_hash;

  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "source", clip.source, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "source_sha256", clip.source_sha256, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "skeleton", clip.skeleton, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_double(g, "fps", motion.fps, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_int64(g, "frames", motion.num_frames(), where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "length_unit", clip.length_unit, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "up_axis", clip.up_axis, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "quaternion_layout", schema::kQuaternionLayout, where));
  MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(g, "config_hash", config_hash, where));

  const hsize_t root_dims[2] = {frames, 3};
  MOTIONMILL_RETURN_IF_ERROR(write_vec3_dataset(g, "root_translation", root_dims, motion.root_translations, 1, level,
                                                where.child("root_translation")));

  const hsize_t rot_dims[3] = {frames, num_joints, 4};
  MOTIONMILL_RETURN_IF_ERROR(h5::write_f32_rows(g, "local_rotations", rot_dims,
                                                quat_rows(motion.local_rotations, num_joints), level,
                                                where.child("local_rotations")));

  const hsize_t vec_dims[3] = {frames, num_joints, 3};
  if (motion.has_joint_translations()) {
    MOTIONMILL_RETURN_IF_ERROR(write_vec3_dataset(g, "translations", vec_dims, motion.joint_translations, num_joints,
                                                  level, where.child("translations")));
    std::vector<std::uint8_t> animated = motion.translation_animated;
    if (animated.empty()) {
      // Not given: a joint is animated where any frame leaves its offset.
      animated.assign(num_joints, 0);
      for (size_t i = 0; i < motion.joint_translations.size(); ++i) {
        const auto j = static_cast<JointIndex>(i % num_joints);
        if (motion.joint_translations[i] != skeleton.offset(j)) animated[static_cast<size_t>(j)] = 1;
      }
    }
    MOTIONMILL_RETURN_IF_ERROR(
        h5::write_u8(g, "translation_animated", animated, where.child("translation_animated")));
  }
  if (!clip.positions.empty()) {
    MOTIONMILL_RETURN_IF_ERROR(
        write_vec3_dataset(g, "positions", vec_dims, clip.positions, num_joints, level, where.child("positions")));
  }

  const h5::Where cwhere = where.child("constraints");
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle constraints, h5::create_group(g, "constraints", cwhere));
  for (size_t i = 0; i < clip.constraints.size(); ++i) {
    const ConstraintRecord& c = clip.constraints[i];
    const std::string name = std::to_string(i) + "_" + c.type;
    const h5::Where at = cwhere.child(name);
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle cg, h5::create_group(constraints.get(), name, at));
    MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(cg.get(), "type", c.type, at));
    MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_string(cg.get(), "joints", join_joints(c.joints), at));
    MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_double(cg.get(), "weight", c.weight, at));
    const std::int64_t span[2] = {c.first, c.last};
    MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_int64_array(cg.get(), "frames", span, at));
    for (const auto& [attr, value] : c.attrs) {
      MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_double(cg.get(), attr, value, at));
    }
    for (const auto& [series_name, values] : c.series) {
      const hsize_t dims[1] = {values.size()};
      MOTIONMILL_RETURN_IF_ERROR(
          h5::write_f32(cg.get(), series_name, dims, values.data(), level, at.child(series_name)));
    }
  }

  const h5::Where mwhere = where.child("metrics");
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle metrics, h5::create_group(g, "metrics", mwhere));
  for (const auto& [metric, value] : clip.metrics) {
    MOTIONMILL_RETURN_IF_ERROR(h5::write_attr_double(metrics.get(), metric, value, mwhere));
  }
  for (const auto& [metric, values] : clip.metric_series) {
    const hsize_t dims[1] = {values.size()};
    MOTIONMILL_RETURN_IF_ERROR(
        h5::write_f32(metrics.get(), metric, dims, values.data(), level, mwhere.child(metric)));
  }
  return {};
}

Status ArchiveWriter::write_clip(const ClipRecord& clip) {
  const h5::Where where{path_, "/clips/" + clip.name};
  MOTIONMILL_RETURN_IF_ERROR(check_open(where.object));
  if (Status s = h5::check_component_name(clip.name, where, "clip"); !s.ok()) return s;
  if (completed_.count(clip.name) > 0)
    return clip_error(ErrorCode::kInvalidArgument, where,
                      "clip is already complete in the archive (carried over by resume); skip it");
  if (clips_in_file_.count(clip.name) > 0)
    return clip_error(ErrorCode::kInvalidArgument, where, "clip was already written");
  const auto skeleton = skeletons_.find(clip.skeleton);
  if (skeleton == skeletons_.end())
    return clip_error(ErrorCode::kNotFound, where,
                      "skeleton \"" + clip.skeleton + "\" is not in the archive (write_skeleton first)");
  MOTIONMILL_RETURN_IF_ERROR(validate_clip(clip, skeleton->second, where));

  const std::string link = "clips/" + clip.name;
  Status s;
  {
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle group, h5::create_group(file_.get(), link, where));
    s = write_clip_contents(group.get(), clip, skeleton->second);
    // Written last: a reader (or a resumed job) trusts a clip only once this is there.
    if (s.ok()) s = h5::write_attr_string(group.get(), "status", clip.status, where);
  }
  if (!s.ok()) {
    H5Ldelete(file_.get(), link.c_str(), H5P_DEFAULT);
    return s;
  }
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) return h5::hdf5_error(where, "cannot flush archive");
  clips_in_file_.insert(clip.name);
  return {};
}

Status ArchiveWriter::write_failure(const FailureRecord& failure) {
  const h5::Where where{path_, "/failures/" + failure.clip};
  MOTIONMILL_RETURN_IF_ERROR(check_open(where.object));
  MOTIONMILL_RETURN_IF_ERROR(h5::check_component_name(failure.clip, where, "clip"));
  const std::string link = "failures/" + failure.clip;
  if (h5::link_exists(file_.get(), link) && H5Ldelete(file_.get(), link.c_str(), H5P_DEFAULT) < 0)
    return h5::hdf5_error(where, "cannot replace the earlier failure record");
  Status s;
  {
    MOTIONMILL_ASSIGN_OR_RETURN(H5Handle group, h5::create_group(file_.get(), link, where));
    s = h5::write_attr_string(group.get(), "source", failure.source, where);
    if (s.ok()) s = h5::write_attr_string(group.get(), "error", failure.error, where);
  }
  if (!s.ok()) {
    H5Ldelete(file_.get(), link.c_str(), H5P_DEFAULT);
    return s;
  }
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) return h5::hdf5_error(where, "cannot flush archive");
  return {};
}

Status ArchiveWriter::close() {
  MOTIONMILL_RETURN_IF_ERROR(check_open("/"));
  const h5::Where root{partial_path(), "/"};
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) return h5::hdf5_error(root, "cannot flush archive");
  if (file_.close() < 0) return h5::hdf5_error(root, "cannot close archive");
  closed_ = true;
  MOTIONMILL_RETURN_IF_ERROR(set_superblock_extension_times(partial_path(), header_seconds_));
  std::error_code ec;
  fs::rename(partial_path(), path_, ec);
  if (ec) return io_error(path_, "cannot move " + partial_path() + " into place: " + ec.message());
  return {};
}

}  // namespace motionmill::io
