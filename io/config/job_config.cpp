#include "io/config/job_config.h"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <system_error>

#include "io/common/text_file.h"
#include "io/config/path_glob.h"
#include "io/config/toml_reader.h"

namespace motionmill::io {

namespace fs = std::filesystem;

namespace {

// Config files are small; anything larger is not a config.
constexpr size_t kMaxConfigBytes = size_t{16} << 20;

std::string resolve(const std::string& directory, const std::string& p) {
  if (p.empty()) return {};
  const fs::path path(p);
  return (path.is_absolute() ? path : fs::path(directory) / path).lexically_normal().string();
}

std::string lower_extension(const std::string& p) {
  std::string ext = fs::path(p).extension().string();
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return ext;
}

ErrorContext file_context(const std::string& path) {
  ErrorContext c;
  c.file = path;
  return c;
}

bool is_input_extension(const std::string& p) {
  const std::string ext = lower_extension(p);
  return ext == ".bvh" || ext == ".npy" || ext == ".csv";
}

// A resolved path given under `key` must exist (when the caller requires files).
Status check_exists(const TableView& t, std::string_view key, const std::string& resolved,
                    const JobLoadOptions& options) {
  if (!options.require_files || resolved.empty()) return {};
  std::error_code ec;
  if (fs::is_regular_file(resolved, ec)) return {};
  return t.error_at(*t.get(key), key, "file not found: " + resolved);
}

Status read_path(const TableView& t, std::string_view key, const std::string& directory,
                 const JobLoadOptions& options, std::string& out) {
  std::string raw;
  MOTIONMILL_RETURN_IF_ERROR(t.get_string(key, raw));
  if (!t.has(key)) return {};
  out = resolve(directory, raw);
  return check_exists(t, key, out, options);
}

Status parse_source(const TableView& t, const std::string& directory, const JobLoadOptions& options,
                    SourceSpec& out) {
  MOTIONMILL_RETURN_IF_ERROR(t.check_keys({"files", "skeleton", "rig", "neutral", "up_axis", "fps"}));
  MOTIONMILL_RETURN_IF_ERROR(t.get_string_array("files", true, out.patterns, &out.pattern_lines));
  MOTIONMILL_RETURN_IF_ERROR(read_path(t, "skeleton", directory, options, out.skeleton));
  MOTIONMILL_RETURN_IF_ERROR(read_path(t, "rig", directory, options, out.rig));
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("neutral", {"rest", "first_frame"}, out.neutral));
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("up_axis", {"auto", "x", "y", "z", "-x", "-y", "-z"}, out.up_axis));
  MOTIONMILL_RETURN_IF_ERROR(t.get_double("fps", 0.0, true, out.fps));

  if (options.require_files && out.patterns.empty()) {
    if (const toml::node* n = t.get("files")) return t.error_at(*n, "files", "no files or patterns given");
    return t.error_here("missing key \"files\" (the input files or globs)");
  }
  if (!options.expand_files || out.patterns.empty()) return {};

  const toml::node& files_node = *t.get("files");
  const toml::array* files_array = files_node.as_array();
  bool any_positions = false;
  for (size_t i = 0; i < out.patterns.size(); ++i) {
    const std::string& pattern = out.patterns[i];
    const toml::node& where = files_array ? *files_array->get(i) : files_node;
    const std::string resolved = resolve(directory, pattern);
    if (!has_glob_chars(pattern)) {
      std::error_code ec;
      if (!fs::is_regular_file(resolved, ec)) {
        if (!options.require_files) continue;
        return t.error_at(where, "files", "file not found: \"" + pattern + "\" (" + resolved + ")");
      }
      if (!is_input_extension(resolved))
        return t.error_at(where, "files", "\"" + pattern + "\": expected a .bvh, .npy or .csv file");
      any_positions = any_positions || lower_extension(resolved) != ".bvh";
      out.files.push_back(resolved);
      continue;
    }
    size_t kept = 0;
    for (std::string& f : expand_glob(resolved)) {
      if (!is_input_extension(f)) continue;  // a README next to the clips is not an error
      any_positions = any_positions || lower_extension(f) != ".bvh";
      out.files.push_back(std::move(f));
      ++kept;
    }
    if (kept == 0 && options.require_files)
      return t.error_at(where, "files", "pattern \"" + pattern + "\" matches no .bvh, .npy or .csv file");
  }
  std::sort(out.files.begin(), out.files.end());
  out.files.erase(std::unique(out.files.begin(), out.files.end()), out.files.end());
  if (any_positions && out.skeleton.empty())
    return t.error_at(files_node, "files",
                      "joint-position input (.npy/.csv) needs source.skeleton (the joints' names and parents)");
  return {};
}

Status parse_scale(const TableView& t, TargetSpec& out) {
  out.has_scale = true;
  // Keys are groups or joint names: any key is allowed, so keep file order by position.
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (auto&& [k, v] : t.table()) entries.emplace_back(&k, &v);
  std::sort(entries.begin(), entries.end(),
            [](const auto& a, const auto& b) { return a.first->source().begin < b.first->source().begin; });
  for (const auto& [k, v] : entries) {
    double factor = 0;
    if (!node_number(*v, factor)) return t.type_error(*v, k->str(), "a finite number (scale factor)");
    if (!(factor > 0))
      return t.error_at(*v, k->str(), "expected a scale factor > 0, got " + format_double(factor));
    if (k->str() == "default") out.scale_default = factor;
    else out.scale.emplace_back(std::string(k->str()), factor);
  }
  return {};
}

Status parse_target(const TableView& t, const std::string& directory, const JobLoadOptions& options,
                    TargetSpec& out) {
  MOTIONMILL_RETURN_IF_ERROR(t.check_keys({"bvh", "skeleton", "rig", "neutral", "scale"}));
  MOTIONMILL_RETURN_IF_ERROR(read_path(t, "bvh", directory, options, out.bvh));
  MOTIONMILL_RETURN_IF_ERROR(read_path(t, "skeleton", directory, options, out.skeleton));
  MOTIONMILL_RETURN_IF_ERROR(read_path(t, "rig", directory, options, out.rig));
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("neutral", {"rest", "first_frame"}, out.neutral));
  const toml::table* scale = nullptr;
  MOTIONMILL_RETURN_IF_ERROR(t.get_table("scale", scale));
  if (scale) MOTIONMILL_RETURN_IF_ERROR(parse_scale(TableView(*scale, t.full_key("scale"), t.file()), out));

  std::vector<std::string_view> given;
  const toml::node* second = nullptr;
  for (std::string_view k : {"bvh", "skeleton", "scale"}) {
    if (!t.has(k)) continue;
    given.push_back(k);
    if (given.size() == 2) second = t.get(k);
  }
  if (given.size() == 1) return {};
  const std::string expected = "expected exactly one of \"bvh\", \"skeleton\" or [target.scale], got ";
  if (given.empty()) return t.error_here(expected + "none");
  std::string got;
  for (size_t i = 0; i < given.size(); ++i) got += (i ? " and \"" : "\"") + std::string(given[i]) + "\"";
  ErrorContext c = file_context(t.file());
  c.line = static_cast<int>(second->source().begin.line);
  c.column = static_cast<int>(second->source().begin.column);
  c.dataset = "target";
  return Status(ErrorCode::kConfig, "target: " + expected + got, std::move(c));
}

Status parse_retarget(const TableView& t, RetargetSpec& out) {
  MOTIONMILL_RETURN_IF_ERROR(t.check_keys({"rest_alignment", "root_translation"}));
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("rest_alignment", {"bone_direction", "none"}, out.rest_alignment));
  const toml::node* rt = t.get("root_translation");
  if (!rt) return {};
  if (rt->is_array()) {
    MOTIONMILL_RETURN_IF_ERROR(t.get_vec3("root_translation", out.root_scale));
    out.root_translation = "scale";
    return {};
  }
  if (!rt->is_string())
    return t.type_error(*rt, "root_translation", "\"leg_ratio\", \"copy\" or an array [sx, sy, sz]");
  return t.get_enum("root_translation", {"leg_ratio", "copy"}, out.root_translation);
}

Status parse_contacts(const TableView& t, ContactsSpec& out) {
  out.enabled = true;
  MOTIONMILL_RETURN_IF_ERROR(t.check_keys({"feet", "foot_height", "foot_speed", "pairs", "pair_distance"}));
  MOTIONMILL_RETURN_IF_ERROR(t.get_bool("feet", out.feet));
  MOTIONMILL_RETURN_IF_ERROR(t.get_double("foot_height", 0.0, false, out.foot_height));
  MOTIONMILL_RETURN_IF_ERROR(t.get_double("foot_speed", 0.0, false, out.foot_speed));
  MOTIONMILL_RETURN_IF_ERROR(t.get_double("pair_distance", 0.0, false, out.pair_distance));
  const toml::node* pairs = t.get("pairs");
  if (!pairs) return {};
  const toml::array* a = pairs->as_array();
  if (!a) return t.type_error(*pairs, "pairs", "an array of [joint, joint] pairs");
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const toml::array* pair = e.as_array();
    if (!pair || pair->size() != 2 || !pair->get(0)->is_string() || !pair->get(1)->is_string())
      return t.error_at(e, "pairs", "element " + std::to_string(i) + ": expected a pair of joint names [\"a\", \"b\"], got " +
                                        describe_node(e));
    out.pairs.push_back({pair->get(0)->as_string()->get(), pair->get(1)->as_string()->get()});
  }
  return {};
}

Status parse_constraint(const TableView& t, ConstraintSpec& out) {
  out.line = static_cast<int>(t.table().source().begin.line);
  MOTIONMILL_RETURN_IF_ERROR(
      t.check_keys({"clip", "type", "joints", "frames", "target", "distance", "point", "weight"}));
  MOTIONMILL_RETURN_IF_ERROR(t.get_string("clip", out.clip));
  if (!t.has("type")) return t.error_here("missing key \"type\" (touch, pin, plant or floor)");
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("type", {"touch", "pin", "plant", "floor"}, out.type));
  if (!t.has("joints")) return t.error_here("missing key \"joints\"");
  MOTIONMILL_RETURN_IF_ERROR(t.get_string_array("joints", false, out.joints));
  const size_t need = out.type == "touch" ? 2 : 1;
  if (out.joints.size() != need)
    return t.error_at(*t.get("joints"), "joints",
                      "a " + out.type + " constraint takes " + std::to_string(need) + (need == 1 ? " joint" : " joints") +
                          ", got " + std::to_string(out.joints.size()));
  for (const std::string& j : out.joints)
    if (j.empty()) return t.error_at(*t.get("joints"), "joints", "empty joint name");

  if (const toml::node* f = t.get("frames")) {
    const toml::array* a = f->as_array();
    if (!a || a->size() != 2 || !a->get(0)->is_integer() || !a->get(1)->is_integer())
      return t.type_error(*f, "frames", "an inclusive frame span [first, last] of two integers");
    out.first = a->get(0)->as_integer()->get();
    out.last = a->get(1)->as_integer()->get();
    if (out.first < 0) return t.error_at(*f, "frames", "first frame must be >= 0, got " + std::to_string(out.first));
    if (out.first > out.last)
      return t.error_at(*f, "frames", "expected [a, b] with a <= b, got [" + std::to_string(out.first) + ", " +
                                          std::to_string(out.last) + "]");
    out.has_frames = true;
  }

  if (out.type != "touch") {
    for (std::string_view k : {"target", "distance"})
      if (t.has(k)) return t.error_at(*t.get(k), k, "only a touch constraint takes \"" + std::string(k) + "\"");
  }
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("target", {"midpoint", "reference"}, out.target));
  if (const toml::node* d = t.get("distance")) {
    if (d->is_string()) {
      std::string ref;
      MOTIONMILL_RETURN_IF_ERROR(t.get_enum("distance", {"reference"}, ref));
      out.distance_from_reference = true;
    } else {
      if (!d->is_number()) return t.type_error(*d, "distance", "\"reference\" or a number >= 0");
      MOTIONMILL_RETURN_IF_ERROR(t.get_double("distance", 0.0, false, out.distance));
      out.distance_from_reference = false;
    }
  }
  if (out.type == "pin") {
    if (!t.has("point")) return t.error_here("a pin constraint needs \"point\" = [x, y, z]");
  } else if (t.has("point")) {
    return t.error_at(*t.get("point"), "point", "only a pin constraint takes \"point\"");
  }
  MOTIONMILL_RETURN_IF_ERROR(t.get_vec3("point", out.point));
  return t.get_double("weight", 0.0, true, out.weight);
}

Status parse_solver(const TableView& t, SolverSpec& out) {
  MOTIONMILL_RETURN_IF_ERROR(
      t.check_keys({"method", "mode", "lambda", "max_iterations", "tolerance", "blend_frames"}));
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("method", {"lm", "gradient_descent"}, out.method));
  MOTIONMILL_RETURN_IF_ERROR(t.get_enum("mode", {"soft", "hard"}, out.mode));
  MOTIONMILL_RETURN_IF_ERROR(t.get_double("lambda", 0.0, true, out.lambda));
  MOTIONMILL_RETURN_IF_ERROR(t.get_int("max_iterations", 1, std::numeric_limits<int>::max(), out.max_iterations));
  MOTIONMILL_RETURN_IF_ERROR(t.get_double("tolerance", 0.0, true, out.tolerance));
  return t.get_int("blend_frames", 0, std::numeric_limits<int>::max(), out.blend_frames);
}

Status parse_output(const TableView& t, const std::string& directory, OutputSpec& out) {
  MOTIONMILL_RETURN_IF_ERROR(t.check_keys({"archive", "positions", "compression", "bvh_dir"}));
  std::string archive = "out/result.h5";
  MOTIONMILL_RETURN_IF_ERROR(t.get_string("archive", archive));
  if (archive.empty()) return t.error_at(*t.get("archive"), "archive", "empty path");
  out.archive = resolve(directory, archive);
  MOTIONMILL_RETURN_IF_ERROR(t.get_bool("positions", out.positions));
  MOTIONMILL_RETURN_IF_ERROR(t.get_int("compression", 0, 9, out.compression));
  std::string bvh_dir;
  MOTIONMILL_RETURN_IF_ERROR(t.get_string("bvh_dir", bvh_dir));
  out.bvh_dir = resolve(directory, bvh_dir);
  return {};
}

// A top-level entry that must be a table (or, for "constraint", an array of tables).
Status table_of(const TableView& root, std::string_view key, const toml::table*& out) {
  return root.get_table(key, out);
}

}  // namespace

Result<JobSpec> parse_job(std::string_view text, const std::string& path_for_messages,
                          const JobLoadOptions& options) {
  MOTIONMILL_ASSIGN_OR_RETURN(toml::table doc, parse_toml(text, path_for_messages));
  JobSpec job;
  job.path = path_for_messages;
  job.text = std::string(text);
  std::error_code ec;
  fs::path abs = fs::absolute(fs::path(path_for_messages), ec);
  if (ec) abs = fs::path(path_for_messages);
  job.directory = abs.lexically_normal().parent_path().string();

  const TableView root(doc, "", path_for_messages);
  MOTIONMILL_RETURN_IF_ERROR(
      root.check_keys({"source", "target", "retarget", "contacts", "constraint", "solver", "output", "job"}));

  const toml::table* t = nullptr;
  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "source", t));
  if (t) {
    MOTIONMILL_RETURN_IF_ERROR(parse_source(TableView(*t, "source", path_for_messages), job.directory, options, job.source));
  } else if (options.require_files) {
    return Status(ErrorCode::kConfig, "missing table [source] (the input files)", file_context(path_for_messages));
  }

  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "target", t));
  if (t) {
    MOTIONMILL_RETURN_IF_ERROR(parse_target(TableView(*t, "target", path_for_messages), job.directory, options, job.target));
  } else if (options.require_target) {
    return Status(ErrorCode::kConfig,
                  "missing table [target] (exactly one of target.bvh, target.skeleton or [target.scale])",
                  file_context(path_for_messages));
  }

  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "retarget", t));
  if (t) MOTIONMILL_RETURN_IF_ERROR(parse_retarget(TableView(*t, "retarget", path_for_messages), job.retarget));

  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "contacts", t));
  if (t) MOTIONMILL_RETURN_IF_ERROR(parse_contacts(TableView(*t, "contacts", path_for_messages), job.contacts));

  if (const toml::node* c = root.get("constraint")) {
    const toml::array* a = c->as_array();
    if (!a || !a->is_array_of_tables())
      return root.type_error(*c, "constraint", "[[constraint]] tables");
    for (size_t i = 0; i < a->size(); ++i) {
      ConstraintSpec spec;
      MOTIONMILL_RETURN_IF_ERROR(parse_constraint(TableView(*a->get(i)->as_table(), "constraint", path_for_messages), spec));
      job.constraints.push_back(std::move(spec));
    }
  }

  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "solver", t));
  if (t) MOTIONMILL_RETURN_IF_ERROR(parse_solver(TableView(*t, "solver", path_for_messages), job.solver));

  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "output", t));
  if (t) {
    MOTIONMILL_RETURN_IF_ERROR(parse_output(TableView(*t, "output", path_for_messages), job.directory, job.output));
  } else {
    job.output.archive = resolve(job.directory, "out/result.h5");
  }

  MOTIONMILL_RETURN_IF_ERROR(table_of(root, "job", t));
  if (t) {
    const TableView jt(*t, "job", path_for_messages);
    MOTIONMILL_RETURN_IF_ERROR(jt.check_keys({"threads"}));
    MOTIONMILL_RETURN_IF_ERROR(jt.get_int("threads", 0, std::numeric_limits<int>::max(), job.threads));
  }
  return job;
}

Result<JobSpec> load_job(const std::string& path, const JobLoadOptions& options) {
  Result<std::string> text = read_file(path, kMaxConfigBytes);
  if (!text.ok()) {
    Status s = std::move(text).take_status();
    return Status(ErrorCode::kConfig, s.message(), s.context());
  }
  return parse_job(*text, path, options);
}

}  // namespace motionmill::io
