#include <cstdint>
#include <cstdio>
#include <filesystem>

#include "io/common/text_file.h"
#include "io/config/job_config.h"
#include "io/config/toml_reader.h"

namespace motionmill::io {

namespace {

// FNV-1a, 64 bit: stable across platforms and runs (std::hash is not).
struct Fnv64 {
  std::uint64_t h = 14695981039346656037ull;
  void add(std::string_view s) {
    for (unsigned char c : s) {
      h ^= c;
      h *= 1099511628211ull;
    }
  }
  // Length-prefixed, so that ("ab", "c") and ("a", "bc") differ.
  void field(std::string_view name, std::string_view value) {
    add(name);
    add("=");
    add(std::to_string(value.size()));
    add(":");
    add(value);
    add("\n");
  }
  void number(std::string_view name, double v) { field(name, format_double(v)); }
};

// A referenced file counts by its path relative to the job folder (moving the whole
// folder keeps the hash) and by its contents (editing the rig changes results).
void file_field(Fnv64& h, std::string_view name, const std::string& path, const std::string& directory) {
  if (path.empty()) {
    h.field(name, "");
    return;
  }
  h.field(name, std::filesystem::path(path).lexically_relative(directory).string());
  Result<std::string> contents = read_file(path, size_t{256} << 20);
  h.field(std::string(name) + ".contents", contents.ok() ? *contents : std::string("<unreadable>"));
}

}  // namespace

std::string config_hash(const JobSpec& job) {
  Fnv64 h;
  h.field("schema", "motionmill.job.1");
  file_field(h, "source.skeleton", job.source.skeleton, job.directory);
  file_field(h, "source.rig", job.source.rig, job.directory);
  h.field("source.neutral", job.source.neutral);
  // Hashed only when not the default, so that archives of jobs without them keep their
  // hash (resume).
  if (job.source.up_axis != "auto") h.field("source.up_axis", job.source.up_axis);
  if (job.source.fps != 30.0) h.number("source.fps", job.source.fps);

  file_field(h, "target.bvh", job.target.bvh, job.directory);
  file_field(h, "target.skeleton", job.target.skeleton, job.directory);
  file_field(h, "target.rig", job.target.rig, job.directory);
  h.field("target.neutral", job.target.neutral);
  h.field("target.has_scale", job.target.has_scale ? "1" : "0");
  h.number("target.scale.default", job.target.scale_default);
  for (const auto& [key, factor] : job.target.scale) h.number("target.scale." + key, factor);

  h.field("retarget.rest_alignment", job.retarget.rest_alignment);
  h.field("retarget.root_translation", job.retarget.root_translation);
  for (double s : job.retarget.root_scale) h.number("retarget.root_scale", s);

  h.field("contacts.enabled", job.contacts.enabled ? "1" : "0");
  h.field("contacts.feet", job.contacts.feet ? "1" : "0");
  h.number("contacts.foot_height", job.contacts.foot_height);
  h.number("contacts.foot_speed", job.contacts.foot_speed);
  for (const auto& pair : job.contacts.pairs) h.field("contacts.pair", pair[0] + "\n" + pair[1]);
  h.number("contacts.pair_distance", job.contacts.pair_distance);

  for (const ConstraintSpec& c : job.constraints) {
    h.field("constraint.clip", c.clip);
    h.field("constraint.type", c.type);
    for (const std::string& j : c.joints) h.field("constraint.joint", j);
    h.field("constraint.frames", c.has_frames ? std::to_string(c.first) + "," + std::to_string(c.last) : "all");
    h.field("constraint.target", c.target);
    h.field("constraint.distance", c.distance_from_reference ? "reference" : format_double(c.distance));
    for (double p : c.point) h.number("constraint.point", p);
    h.number("constraint.weight", c.weight);
  }

  h.field("solver.method", job.solver.method);
  h.field("solver.mode", job.solver.mode);
  h.number("solver.lambda", job.solver.lambda);
  h.field("solver.max_iterations", std::to_string(job.solver.max_iterations));
  h.number("solver.tolerance", job.solver.tolerance);
  h.field("solver.blend_frames", std::to_string(job.solver.blend_frames));
  h.field("output.positions", job.output.positions ? "1" : "0");

  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h.h));
  return hex;
}

}  // namespace motionmill::io
