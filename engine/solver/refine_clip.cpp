#include "engine/solver/refine_clip.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <mutex>
#include <string>

#include "engine/solver/solve_frame.h"

namespace motionmill {

Status refine_clip(const Skeleton& target, const ClipConstraints& constraints, const SolverOptions& options,
                   FrameRange range, Motion& motion, std::span<SolveReport> out_reports) {
  if (motion.num_joints != target.num_joints())
    return error(ErrorCode::kInvalidArgument, "refine_clip: motion has " + std::to_string(motion.num_joints) +
                                                  " joints, target skeleton has " +
                                                  std::to_string(target.num_joints()));
  if (constraints.num_frames() != motion.num_frames())
    return error(ErrorCode::kInvalidArgument, "refine_clip: constraints built for " +
                                                  std::to_string(constraints.num_frames()) +
                                                  " frames, motion has " + std::to_string(motion.num_frames()));
  if (range.first < 0 || range.count < 0 || range.end() > motion.num_frames())
    return error(ErrorCode::kInvalidArgument,
                 "refine_clip: frame range [" + std::to_string(range.first) + ", " + std::to_string(range.end()) +
                     ") outside the motion's " + std::to_string(motion.num_frames()) + " frames");
  if (!out_reports.empty() && static_cast<long long>(out_reports.size()) != motion.num_frames())
    return error(ErrorCode::kInvalidArgument, "refine_clip: out_reports: size " +
                                                  std::to_string(out_reports.size()) + ", need 0 or " +
                                                  std::to_string(motion.num_frames()) + " (frames)");
  if (options.solve_root_translation && motion.root_translations.empty())
    return error(ErrorCode::kInvalidArgument, "refine_clip: motion has no root translations");

  // First error wins by frame order (deterministic message whatever the schedule).
  std::mutex error_mutex;
  long long error_frame = -1;
  Status first_error;
  // One workspace per thread, sized once for the clip's largest frame.
  tbb::enumerable_thread_specific<SolveWorkspace> workspaces(
      [&] { return SolveWorkspace(target, constraints.max_rows()); });
  tbb::parallel_for(tbb::blocked_range<long long>(range.first, range.end(), 16),
                    [&](const tbb::blocked_range<long long>& block) {
                      SolveWorkspace& ws = workspaces.local();
                      for (long long f = block.begin(); f != block.end(); ++f) {
                        SolveReport report;
                        report.converged = true;
                        const std::span<const FrameTerm> terms = constraints.terms(f);
                        if (!terms.empty()) {
                          Status st = solve_frame(target, terms, options, motion.frame_rotations(f),
                                                  motion.root_translations[static_cast<size_t>(f)],
                                                  motion.frame_translations(f), ws, report);
                          if (!st.ok()) {
                            std::lock_guard<std::mutex> lock(error_mutex);
                            if (error_frame < 0 || f < error_frame) {
                              error_frame = f;
                              st.context().frame = f;
                              first_error = std::move(st);
                            }
                            return;
                          }
                        }
                        if (!out_reports.empty()) out_reports[static_cast<size_t>(f)] = report;
                      }
                    });
  return first_error;
}

}  // namespace motionmill
