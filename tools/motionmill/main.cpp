// motionmill: retarget motion capture onto other bodies at dataset scale.
#include <malloc.h>

#include <iostream>

#include "tools/motionmill/commands.h"

int main(int argc, char** argv) {
  // Each per-frame stage of a long clip allocates [frames x joints] arrays. With glibc's
  // defaults they are mmapped and unmapped per stage, and re-faulting those pages cost
  // more than the math (on VMs page faults barely scale with threads). Keep freed memory
  // in the heap for reuse; peak RSS is unchanged (the same arrays are live at the peak).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
  CLI::App app{"motionmill " MOTIONMILL_VERSION " - motion retargeting at dataset scale"};
  app.set_version_flag("--version", "motionmill " MOTIONMILL_VERSION);
  app.require_subcommand(1);
  motionmill::cli::ExitCode exit_code;
  motionmill::cli::add_run_command(app, exit_code);
  motionmill::cli::add_retarget_command(app, exit_code);
  motionmill::cli::add_inspect_command(app, exit_code);
  motionmill::cli::add_export_command(app, exit_code);
  motionmill::cli::add_merge_command(app, exit_code);
  motionmill::cli::add_demo_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return exit_code.value;
}
