// `motionmill demo`: the embedded default job. For now: FK of a built-in 3-joint arm.
#include <cmath>
#include <iostream>

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "tools/motionmill/commands.h"

namespace motionmill::cli {

namespace {
int run_demo() {
  SkeletonDesc desc;
  desc.name = "arm";
  desc.joints = {{"shoulder", "", Vec3(0, 1.5, 0), {}},
                 {"elbow", "shoulder", Vec3(0.3, 0, 0), {}},
                 {"wrist", "elbow", Vec3(0.25, 0, 0), {}}};
  Result<Skeleton> skeleton = build_skeleton(desc);
  if (!skeleton) {
    std::cerr << skeleton.status().to_string() << "\n";
    return 2;
  }
  Motion motion = make_rest_motion(*skeleton, 5, 30.0);
  for (long long f = 0; f < motion.num_frames(); ++f) {
    motion.rotation(f, 1) = so3_exp(Vec3(0, 0, 0.25 * static_cast<double>(f)));
  }
  const Poses poses = compute_poses(*skeleton, motion);
  std::cout << "motionmill demo: forward kinematics of a built-in 3-joint arm\n";
  for (long long f = 0; f < motion.num_frames(); ++f) {
    const Vec3& w = poses.position(f, 2);
    std::cout << "  frame " << f << ": wrist at (" << w.x() << ", " << w.y() << ", " << w.z() << ")\n";
  }
  return 0;
}
}  // namespace

void add_demo_command(CLI::App& app, ExitCode& exit_code) {
  CLI::App* cmd = app.add_subcommand("demo", "Run the embedded default job (no arguments needed)");
  cmd->callback([&exit_code] { exit_code.value = run_demo(); });
}

}  // namespace motionmill::cli
