// `motionmill demo`: the embedded default job (configs/jobs/demo.toml on clips shipped in
// tests/data), written to a temporary archive (or -o), with its summary.
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "io/config/job_config.h"
#include "io/hdf5/archive_summary.h"
#include "tools/motionmill/commands.h"
#include "tools/motionmill/execute_run.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {

struct DemoArgs {
  std::string output;
  int threads = 0;
};

int run_demo(const DemoArgs& a) {
  const std::string job_path = std::string(MOTIONMILL_DATA_DIR) + "/configs/jobs/demo.toml";
  std::optional<RunRequest> made = make_run_request(io::load_job(job_path));
  if (!made) return 2;
  RunRequest& request = *made;
  std::string output = a.output;
  if (output.empty()) {
    const auto dir = std::filesystem::temp_directory_path() / ("motionmill-demo-" + std::to_string(getpid()));
    output = (dir / "demo.h5").string();
  }
  std::cerr << "motionmill demo: " << job_path << " (" << request.files.size() << " clips) -> " << output << "\n";
  request.job.archive.overwrite = true;
  request.archive_path = output;
  request.run.threads = a.threads;
  const int rc = execute_run(request);
  if (rc != 2) {
    Result<std::string> summary = io::summarize_archive(output);
    if (summary.ok()) std::cout << *summary;
  }
  return rc;
}

}  // namespace

void add_demo_command(CLI::App& app, ExitCode& exit_code) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand("demo", "Run the embedded default job (no arguments needed)");
  cmd->add_option("-o,--output", a->output, "Archive to write (default: a temporary file)");
  cmd->add_option("--threads", a->threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  cmd->callback([a, &exit_code] { exit_code.value = run_demo(*a); });
}

}  // namespace motionmill::cli
