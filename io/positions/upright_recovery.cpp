#include "io/positions/upright_recovery.h"

#include "engine/motion/world_turn.h"
#include "io/bvh/bvh_up_axis.h"

namespace motionmill::io {

Result<RecoveredMotion> recover_upright(const SkeletonDesc& topology, std::vector<Vec3>& positions, double fps,
                                       const std::optional<UpAxisGuess>& forced) {
  RecoverOptions options;
  options.median_lengths = true;
  options.typical_neutral_frame = true;
  UpAxisGuess up;
  if (forced) {
    up = *forced;
  } else {
    MOTIONMILL_ASSIGN_OR_RETURN(RecoveredMotion recovered, recover_rotations(topology, positions, fps, options));
    up = guess_clip_up_axis(recovered.skeleton, recovered.motion);
    if (!up.confident || (up.axis == topology.up_axis && up.sign > 0)) return recovered;
  }
  SkeletonDesc oriented = topology;
  oriented.up_axis = up.axis;
  if (up.sign < 0) {
    const Quat turn = half_turn_after(up.axis);
    for (Vec3& x : positions) x = turn * x;
  }
  return recover_rotations(oriented, positions, fps, options);
}

}  // namespace motionmill::io
