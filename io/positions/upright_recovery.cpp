#include "io/positions/upright_recovery.h"

#include "engine/motion/world_turn.h"
#include "io/bvh/bvh_up_axis.h"

namespace motionmill::io {

Result<UprightRecovery> recover_upright(const SkeletonDesc& topology, std::vector<Vec3>& positions, double fps,
                                       const std::optional<UpAxisGuess>& forced) {
  RecoverOptions options;
  options.median_lengths = true;
  options.typical_neutral_frame = true;
  UprightRecovery out;
  if (forced) {
    out.up = *forced;
  } else {
    MOTIONMILL_ASSIGN_OR_RETURN(out.recovered, recover_rotations(topology, positions, fps, options));
    out.up = guess_clip_up_axis(out.recovered.skeleton, out.recovered.motion);
    if (!out.up.confident || (out.up.axis == topology.up_axis && out.up.sign > 0)) return out;
  }
  SkeletonDesc oriented = topology;
  oriented.up_axis = out.up.axis;
  if (out.up.sign < 0) {
    const Quat turn = half_turn_after(out.up.axis);
    for (Vec3& x : positions) x = turn * x;
    out.turned = true;
  }
  MOTIONMILL_ASSIGN_OR_RETURN(out.recovered, recover_rotations(oriented, positions, fps, options));
  return out;
}

}  // namespace motionmill::io
