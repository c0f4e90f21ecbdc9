#pragma once
// refine_clip: the "refine constrained frames" stage of the clip pipeline (DESIGN §6).
// For every frame of `range` that has terms in `constraints`, runs solve_frame starting
// from that frame's own rotations in `target_motion` (the transfer) and writes the result
// back in place. Frames without terms are not touched (bit for bit), nor are frames whose
// terms are all satisfied at the transfer.
// Warm starts: inside a chunk of kWarmStartChunk frames (aligned to absolute frame numbers)
// frames are solved in order, each starting from the previous frame's correction
// (input^-1 * result per joint) applied to its own input when that lowers its objective;
// a chunk's first frame starts from its input. Constrained spans are smooth in time, so
// this about halves the iterations on foot plants (21 -> 11 per frame on the CMU walk) and
// makes neighbouring frames stop at nearby poses where the objective is nearly flat.
// Parallel over chunks (oneTBB): the result is identical whatever the thread count,
// and for any split of the clip into ranges at multiples of kWarmStartChunk.
// Sizes: out_reports is empty or has one entry per motion frame ([F], indexed by frame);
// entries of frames outside `range` are not written, frames without terms get a default
// (converged, 0 iterations) report.
// Rejects (Status): a motion that does not match the skeleton (joint count), constraints
// built for another frame count, a range outside the motion, out_reports of another size,
// solver options out of range.

#include <span>

#include "engine/constraints/clip_constraints.h"
#include "engine/core/status.h"
#include "engine/motion/motion.h"
#include "engine/skeleton/skeleton.h"
#include "engine/solver/solver_options.h"

namespace motionmill {

// A chunk's first frame starts cold, and on frames whose objective is nearly flat along a
// direction (a near-straight leg's swivel) a cold and a warm solve can stop at different
// poses: fewer, longer chunks mean fewer such seams. 256 still gives two chunks per
// pipeline frame block (512) and 800 for a 200k-frame clip.
inline constexpr long long kWarmStartChunk = 256;

Status refine_clip(const Skeleton& target, const ClipConstraints& constraints, const SolverOptions& options,
                   FrameRange range, Motion& target_motion, std::span<SolveReport> out_reports);

}  // namespace motionmill
