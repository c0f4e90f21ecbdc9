// `motionmill run JOB.toml`: a config-driven batch job over a motion library.
#include <iostream>

#include "tools/motionmill/commands.h"
#include "tools/motionmill/execute_run.h"
#include "tools/motionmill/run_support.h"

namespace motionmill::cli {

namespace {
struct RunArgs {
  std::string job_path;
  int threads = -1;
  bool resume = false, overwrite = false, quiet = false, fail_fast = false;
  std::string shard, report;
};

int run_job(const RunArgs& args) {
  std::optional<RunRequest> made = make_run_request(io::load_job(args.job_path));
  if (!made) return 2;
  RunRequest& request = *made;
  request.job.archive.resume = args.resume;
  request.job.archive.overwrite = args.overwrite;
  if (args.threads >= 0) request.run.threads = args.threads;
  request.run.fail_fast = args.fail_fast;
  request.report_path = args.report;
  request.quiet = args.quiet;
  if (!args.shard.empty()) {
    Result<Shard> shard = parse_shard(args.shard);
    if (!shard.ok()) {
      print_error(shard.status());
      return 2;
    }
    request.shard = *shard;
  } else {
    std::string from;
    request.shard = shard_from_environment(nullptr, &from);
    if (request.shard && !args.quiet)
      std::cerr << "motionmill: shard " << request.shard->index << "/" << request.shard->count << " from " << from
                << "\n";
  }
  return execute_run(request);
}
}  // namespace

void add_run_command(CLI::App& app, ExitCode& exit_code) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run a job config over a motion library (DESIGN §10)");
  cmd->add_option("job", args->job_path, "Job config (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores; default: [job] threads)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--resume", args->resume, "Keep clips an interrupted run finished; redo the rest");
  cmd->add_flag("--overwrite", args->overwrite, "Replace an existing archive");
  cmd->add_option("--shard", args->shard,
                  "Run shard K of N (0-based) into OUT.shard-K-of-N.h5; default from Slurm/MPI environment");
  cmd->add_option("--report", args->report, "Write a JSON run report (per clip and totals)");
  cmd->add_flag("--fail-fast", args->fail_fast, "Stop at the first failing clip");
  cmd->add_flag("--quiet", args->quiet, "No progress line or summary");
  cmd->callback([args, &exit_code] { exit_code.value = run_job(*args); });
}

}  // namespace motionmill::cli
