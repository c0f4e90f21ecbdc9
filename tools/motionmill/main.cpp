// motionmill: retarget motion capture onto other bodies at dataset scale.
#include <malloc.h>

#include <iostream>

#include "tools/motionmill/commands.h"

int main(int argc, char** argv) {
  // Release builds replace malloc with oneTBB's scalable allocator (MOTIONMILL_TBBMALLOC),
  // which reuses freed per-clip arrays per thread; this call then has no effect. With glibc's
  // malloc (sanitizer builds), the default mmap threshold adapts upwards after the first free,
  // after which clips of other sizes fragment the heap and RSS grows with the library (600 MB
  // after 60 clips of 3000 frames, for a 20 MB live heap); a fixed 1 MB threshold returns every
  // large array to the OS when it is freed, at the cost of faulting fresh pages per clip.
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
