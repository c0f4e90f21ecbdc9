// motionmill: retarget motion capture onto other bodies at dataset scale.
#include <malloc.h>

#include <iostream>

#include "tools/motionmill/commands.h"

int main(int argc, char** argv) {
  // Every clip allocates [frames x joints] arrays of a few MB. glibc's default mmap
  // threshold adapts upwards after the first free, after which these arrays come from the
  // heap; clips of other sizes then fragment it and RSS grows with the library (600 MB
  // after 60 clips of 3000 frames, for a 20 MB live heap). A fixed 1 MB threshold returns
  // every large array to the OS when it is freed: peak RSS stays that of the clips in
  // flight (46 MB for the same job), at the cost of faulting fresh pages per clip.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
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
