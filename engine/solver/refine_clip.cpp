#include "engine/solver/refine_clip.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <mutex>
#include <numbers>
#include <string>

#include "engine/math/so3.h"
#include "engine/solver/solve_frame.h"

namespace motionmill {

namespace {

// Per-thread buffers of refine_chunk.
struct ChunkState {
  SolveWorkspace ws;
  std::vector<Quat> input, correction, start;
};

// The frames of one chunk in order, each starting from the previous frame's correction
// (when the previous frame was solved). On error, `failed_frame` is the frame.
Status refine_chunk(const Skeleton& target, const ClipConstraints& constraints, const SolverOptions& options,
                    FrameRange frames, Motion& motion, std::span<SolveReport> out_reports, ChunkState& cs,
                    long long& failed_frame) {
  const size_t nj = cs.input.size();
  bool warm = false;  // cs.correction holds the previous frame's
  for (long long f = frames.first; f != frames.end(); ++f) {
    SolveReport report;
    report.converged = true;
    const std::span<const FrameTerm> terms = constraints.terms(f);
    const std::span<Quat> rot = motion.frame_rotations(f);
    bool changed = false;
    if (!terms.empty()) {
      std::copy(rot.begin(), rot.end(), cs.input.begin());
      if (warm) {
        for (size_t k = 0; k < nj; ++k) cs.start[k] = cs.input[k] * cs.correction[k];
      }
      Status st = solve_frame(target, terms, options, rot, motion.root_translations[static_cast<size_t>(f)],
                              motion.frame_translations(f), cs.ws, report,
                              warm ? std::span<const Quat>(cs.start) : std::span<const Quat>());
      if (!st.ok()) {
        failed_frame = f;
        return st;
      }
      changed = report.iterations > 0;
    }
    if (changed) {
      for (size_t k = 0; k < nj; ++k) {
        cs.correction[k] = cs.input[k].conjugate() * rot[k];
        // Most joints are not variables of the solve and keep their rotation exactly. The
        // correction is the product angle_between(input, rot) takes the angle of.
        if (cs.input[k].coeffs() == rot[k].coeffs()) continue;
        const double deg = rotation_angle(cs.correction[k]) * 180.0 / std::numbers::pi;
        report.deviation_sum_deg += deg;
        report.max_deviation_deg = std::max(report.max_deviation_deg, deg);
      }
    }
    warm = changed;
    if (!out_reports.empty()) out_reports[static_cast<size_t>(f)] = report;
  }
  return {};
}

}  // namespace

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
  const auto nj = static_cast<size_t>(target.num_joints());
  // One workspace per thread, sized once for the clip's largest frame.
  tbb::enumerable_thread_specific<ChunkState> states([&] {
    return ChunkState{SolveWorkspace(target, constraints.max_rows()), std::vector<Quat>(nj),
                      std::vector<Quat>(nj), std::vector<Quat>(nj)};
  });
  // Chunks of kWarmStartChunk frames aligned to absolute frame numbers, in parallel; a
  // chunk's result depends only on its own frames, whatever the schedule.
  const long long first_chunk = range.first / kWarmStartChunk;
  const long long end_chunk = (range.end() + kWarmStartChunk - 1) / kWarmStartChunk;
  tbb::parallel_for(tbb::blocked_range<long long>(first_chunk, end_chunk, 1),
                    [&](const tbb::blocked_range<long long>& chunks) {
                      ChunkState& cs = states.local();
                      for (long long c = chunks.begin(); c != chunks.end(); ++c) {
                        const long long begin = std::max(range.first, c * kWarmStartChunk);
                        const long long end = std::min(range.end(), (c + 1) * kWarmStartChunk);
                        long long failed_frame = -1;
                        Status st = refine_chunk(target, constraints, options, {begin, end - begin}, motion,
                                                 out_reports, cs, failed_frame);
                        if (!st.ok()) {
                          std::lock_guard<std::mutex> lock(error_mutex);
                          if (error_frame < 0 || failed_frame < error_frame) {
                            error_frame = failed_frame;
                            st.context().frame = failed_frame;
                            first_error = std::move(st);
                          }
                          return;
                        }
                      }
                    });
  return first_error;
}

}  // namespace motionmill
