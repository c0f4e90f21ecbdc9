#include "io/hdf5/archive_summary.h"

#include <exception>
#include <sstream>

#include "io/hdf5/archive_reader.h"
#include "io/hdf5/h5_io.h"

namespace motionmill::io {

namespace {

// Every dataset below `group` (recursively), "  name  shape" lines in name order.
void describe_datasets(hid_t group, const h5::Where& where, const std::string& prefix, std::ostringstream& out) {
  Result<std::vector<std::string>> names = h5::child_names(group, where);
  if (!names.ok()) {
    out << "    (" << names.status().to_string() << ")\n";
    return;
  }
  for (const std::string& name : *names) {
    const h5::Where at = where.child(name);
    Result<H5I_type_t> type = h5::object_type(group, name, at);
    if (!type.ok()) continue;
    if (*type == H5I_GROUP) {
      Result<H5Handle> child = h5::open_group(group, name, at);
      if (child.ok()) describe_datasets(child->get(), at, prefix + name + "/", out);
      continue;
    }
    Result<h5::DatasetInfo> info = h5::dataset_info(group, name, at);
    if (!info.ok()) continue;
    const char* type_name = info->type_class == H5T_FLOAT     ? "float"
                            : info->type_class == H5T_INTEGER ? "int"
                            : info->type_class == H5T_STRING  ? "string"
                                                              : "other";
    out << "    " << prefix << name << "  " << type_name << info->type_size * 8 << " "
        << h5::shape_string(info->dims) << "\n";
  }
}

std::string attr_text(hid_t obj, const std::string& name, const h5::Where& where) {
  if (!h5::has_attr(obj, name)) return "(none)";
  Result<std::string> text = h5::read_attr_as_text(obj, name, where);
  return text.ok() ? *text : "(" + text.status().message() + ")";
}

}  // namespace

Result<std::string> summarize_archive(const std::string& path) {
  try {
    MOTIONMILL_ASSIGN_OR_RETURN(const ArchiveReader reader, ArchiveReader::open(path));
    // A second, raw handle for what the reader does not expose (dataset shapes, attrs of
    // incomplete clips); the library shares one open file between the two.
    H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Kind::kFile);
    if (!file) return h5::hdf5_error({path, "/"}, "cannot open archive");
    const h5::Where root{path, "/"};
    std::ostringstream out;
    out << "archive " << path << "\n";
    for (const char* attr : {"schema", "schema_version", "generator", "created"}) {
      out << "  " << attr << ": " << attr_text(file.get(), attr, root) << "\n";
    }
    Result<std::string> job = reader.root_attribute("job_config");
    out << "  job_config: " << (job.ok() ? std::to_string(job->size()) + " bytes of TOML" : "(none)") << "\n";

    const std::vector<std::string> skeletons = reader.skeleton_names();
    out << "skeletons (" << skeletons.size() << "):\n";
    for (const std::string& name : skeletons) {
      Result<Skeleton> skeleton = reader.read_skeleton(name);
      if (skeleton.ok())
        out << "  " << name << ": " << skeleton->num_joints() << " joints\n";
      else
        out << "  " << name << ": unreadable: " << skeleton.status().to_string() << "\n";
    }

    const std::vector<std::string> clips = reader.clip_names();
    out << "clips (" << clips.size() << "):\n";
    for (const std::string& name : clips) {
      const h5::Where where{path, "/clips/" + name};
      Result<H5Handle> group = h5::open_group(file.get(), "clips/" + name, where);
      if (!group.ok()) {
        out << "  " << name << ": " << group.status().to_string() << "\n";
        continue;
      }
      const hid_t g = group->get();
      const std::string status = h5::has_attr(g, "status") ? attr_text(g, "status", where)
                                                            : "incomplete (writer interrupted)";
      out << "  " << name << ": status " << status << ", " << attr_text(g, "frames", where) << " frames at "
          << attr_text(g, "fps", where) << " fps, skeleton " << attr_text(g, "skeleton", where) << ", source "
          << attr_text(g, "source", where) << "\n";
      describe_datasets(g, where, "", out);
      if (h5::link_exists(g, "metrics")) {
        Result<H5Handle> metrics = h5::open_group(g, "metrics", where.child("metrics"));
        if (metrics.ok()) {
          Result<std::vector<std::string>> names = h5::attr_names(metrics->get(), where.child("metrics"));
          if (names.ok() && !names->empty()) {
            out << "    metrics:";
            for (const std::string& metric : *names)
              out << " " << metric << "=" << attr_text(metrics->get(), metric, where.child("metrics"));
            out << "\n";
          }
        }
      }
    }

    const std::vector<FailureRecord> failures = reader.failures();
    out << "failures (" << failures.size() << "):\n";
    for (const FailureRecord& f : failures) out << "  " << f.clip << " (" << f.source << "): " << f.error << "\n";
    return out.str();
  } catch (const std::exception& e) {
    return h5::archive_error(ErrorCode::kInternal, {path, "/"}, std::string("unexpected exception: ") + e.what());
  }
}

}  // namespace motionmill::io
