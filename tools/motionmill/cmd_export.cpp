// `motionmill export ARCHIVE.h5 -o DIR_OR_FILE.bvh [--clip NAME]`: archive clips back to BVH.
#include <filesystem>
#include <iostream>

#include "io/bvh/bvh_writer.h"
#include "io/hdf5/archive_reader.h"
#include "tools/motionmill/commands.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {

struct ExportArgs {
  std::string archive, output, clip;
};

int export_clips(const ExportArgs& a) {
  Result<io::ArchiveReader> reader = io::ArchiveReader::open(a.archive);
  if (!reader.ok()) {
    print_error(reader.status());
    return 2;
  }
  std::vector<std::string> clips = reader->clip_names();
  if (!a.clip.empty()) {
    if (std::find(clips.begin(), clips.end(), a.clip) == clips.end()) {
      std::cerr << a.archive << ": error: no clip \"" << a.clip << "\" (" << clips.size() << " clips; see inspect)\n";
      return 2;
    }
    clips = {a.clip};
  }
  const bool to_file = std::filesystem::path(a.output).extension() == ".bvh";
  if (to_file && clips.size() != 1) {
    std::cerr << "export: " << clips.size() << " clips need a directory for -o (or pick one with --clip)\n";
    return 2;
  }
  if (!to_file) {
    std::error_code ec;
    std::filesystem::create_directories(a.output, ec);
  }
  int failed = 0;
  for (const std::string& name : clips) {
    Result<io::ClipRecord> clip = reader->read_clip(name);
    if (!clip.ok()) {
      print_error(clip.status());
      ++failed;
      continue;
    }
    Result<Skeleton> skeleton = reader->read_skeleton(clip->skeleton);
    if (!skeleton.ok()) {
      print_error(skeleton.status());
      ++failed;
      continue;
    }
    const std::string path = to_file ? a.output : a.output + "/" + name + ".bvh";
    Status st = io::write_bvh(path, *skeleton, clip->motion, {});
    if (!st.ok()) {
      print_error(st);
      ++failed;
      continue;
    }
    std::cerr << "exported " << name << " -> " << path << "\n";
  }
  return failed ? 1 : 0;
}

}  // namespace

void add_export_command(CLI::App& app, ExitCode& exit_code) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand("export", "Write archive clips back as BVH");
  cmd->add_option("archive", a->archive, "A motionmill archive (.h5)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "A .bvh file (one clip) or a directory")->required();
  cmd->add_option("--clip", a->clip, "Only this clip");
  cmd->callback([a, &exit_code] { exit_code.value = export_clips(*a); });
}

}  // namespace motionmill::cli
