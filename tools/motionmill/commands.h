#pragma once
// Each subcommand registers itself on the root app and runs through a callback that
// stores its exit code (0 ok, 1 some clips failed, 2 usage/config error).

#include <CLI/CLI.hpp>

namespace motionmill::cli {

struct ExitCode {
  int value = 0;
};

void add_run_command(CLI::App& app, ExitCode& exit_code);
void add_retarget_command(CLI::App& app, ExitCode& exit_code);
void add_inspect_command(CLI::App& app, ExitCode& exit_code);
void add_export_command(CLI::App& app, ExitCode& exit_code);
void add_merge_command(CLI::App& app, ExitCode& exit_code);
void add_demo_command(CLI::App& app, ExitCode& exit_code);

}  // namespace motionmill::cli
