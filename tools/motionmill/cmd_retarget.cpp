// `motionmill retarget IN -o OUT`: one clip onto a target body, through the same pipeline
// as `run` (so the archive of a clip is the same bits either way).
#include <filesystem>
#include <iostream>

#include "io/common/text_file.h"
#include "tools/motionmill/commands.h"
#include "tools/motionmill/execute_run.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {

struct RetargetArgs {
  std::string input, output, config;
  std::string target_bvh, target_rig, target_skeleton, target_rig_map, source_rig, source_skeleton, source_up;
  std::vector<std::string> scale;
  std::string rest_alignment, root_translation;
  double source_fps = 0;  // 0 = the config's (default 30)
  int threads = 0;
  bool overwrite = false, quiet = false;
  std::string report;
};

Status config_error(const std::string& message) { return error(ErrorCode::kInvalidArgument, message); }

// A TOML with [[joint]] tables is a skeleton file (a body); one with [map] is a rig
// preset (a name map). `--target-rig` takes either.
bool looks_like_skeleton_file(const std::string& path) {
  Result<std::string> text = io::read_file(path, 64 << 20);
  return text.ok() && text->find("[[joint]]") != std::string::npos;
}

Result<io::JobSpec> build_job(const RetargetArgs& a) {
  io::JobSpec job;
  if (!a.config.empty()) {
    io::JobLoadOptions load;
    load.expand_files = false;
    load.require_files = false;
    load.require_target = false;
    MOTIONMILL_ASSIGN_OR_RETURN(job, io::load_job(a.config, load));
  } else {
    job.target.has_scale = false;
  }
  const auto abs = [](const std::string& p) { return std::filesystem::absolute(p).lexically_normal().string(); };
  // Command-line flags win over the config.
  std::string target_skeleton = a.target_skeleton, target_rig_map = a.target_rig_map;
  if (!a.target_rig.empty()) {
    (looks_like_skeleton_file(a.target_rig) ? target_skeleton : target_rig_map) = a.target_rig;
  }
  const int bodies = !a.target_bvh.empty() + !target_skeleton.empty() + !a.scale.empty();
  if (bodies > 1) return config_error("give one target body: --target-bvh, --target-skeleton or --scale");
  if (bodies == 1) {
    job.target.bvh.clear();
    job.target.skeleton.clear();
    job.target.has_scale = false;
    job.target.scale.clear();
  }
  if (!a.target_bvh.empty()) job.target.bvh = abs(a.target_bvh);
  if (!target_skeleton.empty()) job.target.skeleton = abs(target_skeleton);
  if (!target_rig_map.empty()) job.target.rig = abs(target_rig_map);
  for (const std::string& s : a.scale) {
    const size_t eq = s.find('=');
    double factor = 0;
    if (eq == std::string::npos || eq == 0) return config_error("--scale: expected GROUP=F, got \"" + s + "\"");
    try {
      factor = std::stod(s.substr(eq + 1));
    } catch (...) {
      return config_error("--scale: expected a number after '=', got \"" + s + "\"");
    }
    if (!(factor > 0)) return config_error("--scale: factor must be positive, got \"" + s + "\"");
    job.target.has_scale = true;
    const std::string key = s.substr(0, eq);
    if (key == "default") job.target.scale_default = factor;
    else job.target.scale.emplace_back(key, factor);
  }
  if (job.target.bvh.empty() && job.target.skeleton.empty() && !job.target.has_scale)
    return config_error("no target body: give --target-bvh, --target-skeleton (or --target-rig SKELETON.toml), "
                        "--scale GROUP=F, or --config with a [target] table");
  if (!a.source_rig.empty()) job.source.rig = abs(a.source_rig);
  if (!a.source_skeleton.empty()) job.source.skeleton = abs(a.source_skeleton);
  if (!a.source_up.empty()) job.source.up_axis = a.source_up;
  if (a.source_fps > 0) job.source.fps = a.source_fps;
  if (!a.rest_alignment.empty()) job.retarget.rest_alignment = a.rest_alignment;
  if (!a.root_translation.empty()) job.retarget.root_translation = a.root_translation;
  job.source.files = {abs(a.input)};
  job.output.archive = abs(a.output);
  return job;
}

int run_retarget(const RetargetArgs& args) {
  std::optional<RunRequest> made = make_run_request(build_job(args));
  if (!made) return 2;
  RunRequest& request = *made;
  request.job.archive.overwrite = args.overwrite;
  request.run.threads = args.threads;
  request.report_path = args.report;
  request.quiet = args.quiet;
  request.offers_resume = false;
  return execute_run(request);
}

}  // namespace

void add_retarget_command(CLI::App& app, ExitCode& exit_code) {
  auto a = std::make_shared<RetargetArgs>();
  CLI::App* cmd = app.add_subcommand("retarget", "Retarget one clip onto a target body");
  cmd->add_option("input", a->input, "Reference motion: .bvh, or joint positions .npy/.csv (with --source-skeleton)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "Output: .h5 archive (schema v1) or .bvh")->required();
  cmd->add_option("--target-bvh", a->target_bvh, "Target body: the HIERARCHY of this BVH")->check(CLI::ExistingFile);
  cmd->add_option("--target-rig", a->target_rig,
                  "Target: a skeleton file (TOML with [[joint]]) as the body, or a rig preset (TOML with [map]) "
                  "naming the target's joints")
      ->check(CLI::ExistingFile);
  cmd->add_option("--target-skeleton", a->target_skeleton, "Target body: a skeleton file (DESIGN §10)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--target-rig-map", a->target_rig_map, "Rig preset for the target's joint names")
      ->check(CLI::ExistingFile);
  cmd->add_option("--scale", a->scale,
                  "Target = the reference with scaled bones: GROUP=F (arms, legs, spine, neck, head, hands, feet, "
                  "default) or JOINT=F; repeatable");
  cmd->add_option("--source-rig", a->source_rig, "Rig preset for the reference's joint names")->check(CLI::ExistingFile);
  cmd->add_option("--source-skeleton", a->source_skeleton, "Topology (skeleton file) for .npy/.csv positions input")
      ->check(CLI::ExistingFile);
  cmd->add_option("--source-up", a->source_up,
                  "The reference's up axis: auto (default: guessed from the poses) | y | z | x | -y | -z | -x "
                  "(-y: Y down, e.g. a camera frame)")
      ->check(CLI::IsMember({"auto", "x", "y", "z", "-x", "-y", "-z"}));
  cmd->add_option("--source-fps", a->source_fps, "Frame rate of .npy/.csv positions input (default 30; BVH carries its own)")
      ->check(CLI::Range(0.001, 1e5));
  cmd->add_option("--rest-alignment", a->rest_alignment, "bone_direction (default) | none")
      ->check(CLI::IsMember({"bone_direction", "none"}));
  cmd->add_option("--root-translation", a->root_translation, "leg_ratio (default) | copy")
      ->check(CLI::IsMember({"leg_ratio", "copy"}));
  cmd->add_option("--config", a->config, "Job config whose tables apply (files and archive come from IN and -o)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--threads", a->threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output archive");
  cmd->add_option("--report", a->report, "Write a JSON report");
  cmd->add_flag("--quiet", a->quiet, "No summary line");
  cmd->callback([a, &exit_code] { exit_code.value = run_retarget(*a); });
}

}  // namespace motionmill::cli
