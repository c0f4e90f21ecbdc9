// `motionmill merge OUT.h5 SHARD.h5...`: one archive from the shards of a job.
// The result is a self-contained archive (every clip copied), not an index of external
// links: it survives moving and deleting the shards, and h5py reads it without them.
#include <iostream>

#include "io/hdf5/archive_reader.h"
#include "io/hdf5/archive_writer.h"
#include "tools/motionmill/commands.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {

struct MergeArgs {
  std::string output;
  std::vector<std::string> shards;
  int compression = 4;
  bool overwrite = false;
};

int merge(const MergeArgs& a) {
  std::vector<io::ArchiveReader> readers;
  for (const std::string& path : a.shards) {
    Result<io::ArchiveReader> r = io::ArchiveReader::open(path);
    if (!r.ok()) {
      print_error(r.status());
      return 2;
    }
    readers.push_back(std::move(r).value());
  }
  io::ArchiveOptions options;
  options.compression = a.compression;
  options.overwrite = a.overwrite;
  if (!readers.empty()) {
    Result<std::string> config = readers.front().root_attribute("job_config");
    if (config.ok()) options.job_config = *config;
  }
  Result<io::ArchiveWriter> writer = io::ArchiveWriter::create(a.output, options);
  if (!writer.ok()) {
    print_error(writer.status());
    return 2;
  }
  size_t clips = 0, failures = 0;
  for (const io::ArchiveReader& r : readers) {
    for (const std::string& name : r.skeleton_names()) {
      Result<Skeleton> s = r.read_skeleton(name);
      Status st = s.ok() ? writer->write_skeleton(name, *s) : s.status();
      if (!st.ok()) {
        print_error(st);
        return 2;
      }
    }
    for (const std::string& name : r.clip_names()) {
      Result<io::ClipRecord> clip = r.read_clip(name);
      Status st = clip.ok() ? writer->write_clip(*clip) : clip.status();
      if (!st.ok()) {
        print_error(st);
        return 2;
      }
      ++clips;
    }
    for (const io::FailureRecord& f : r.failures()) {
      Status st = writer->write_failure(f);
      if (!st.ok()) {
        print_error(st);
        return 2;
      }
      ++failures;
    }
  }
  Status st = writer->close();
  if (!st.ok()) {
    print_error(st);
    return 2;
  }
  std::cerr << "merged " << readers.size() << " archives: " << clips << " clips, " << failures << " failures -> "
            << a.output << "\n";
  return failures ? 1 : 0;
}

}  // namespace

void add_merge_command(CLI::App& app, ExitCode& exit_code) {
  auto a = std::make_shared<MergeArgs>();
  CLI::App* cmd = app.add_subcommand("merge", "Merge shard archives (run --shard K/N) into one archive");
  cmd->add_option("output", a->output, "The merged archive (.h5)")->required();
  cmd->add_option("shards", a->shards, "Shard archives")->required()->check(CLI::ExistingFile);
  cmd->add_option("--compression", a->compression, "gzip level of the merged archive (0 = none)")
      ->check(CLI::Range(0, 9));
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing output");
  cmd->callback([a, &exit_code] { exit_code.value = merge(*a); });
}

}  // namespace motionmill::cli
