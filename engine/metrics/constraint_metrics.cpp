#include "engine/metrics/constraint_metrics.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace motionmill {

double foot_skate(const ClipConstraints& cc, const Poses& poses) {
  const int up = axis_index(cc.up_axis());
  double travel = 0;
  long long steps = 0;
  for (const Constraint& c : cc.constraints()) {
    if (c.type != ConstraintType::kPlant || c.joints.size() != 1) continue;
    for (long long f = c.first + 1; f <= c.last; ++f) {
      Vec3 d = poses.position(f, c.joints[0]) - poses.position(f - 1, c.joints[0]);
      d[up] = 0;
      travel += d.norm();
      ++steps;
    }
  }
  return steps > 0 ? travel / static_cast<double>(steps) : 0.0;
}

namespace {

double max_acceleration(const Poses& p, long long frames, JointIndex j) {
  double worst = 0;
  for (long long f = 1; f + 1 < frames; ++f)
    worst = std::max(worst, (p.position(f + 1, j) - 2.0 * p.position(f, j) + p.position(f - 1, j)).norm());
  return worst;
}

}  // namespace

Result<ConstraintMetrics> measure_constraints(const ConstraintMetricsInput& in) {
  if (in.target == nullptr || in.constraints == nullptr || in.transfer_poses == nullptr ||
      in.refined_poses == nullptr)
    return error(ErrorCode::kInvalidArgument, "measure_constraints: an input is null");
  const ClipConstraints& cc = *in.constraints;
  const long long frames = cc.num_frames();
  const int nj = in.target->num_joints();
  const size_t need = static_cast<size_t>(frames) * static_cast<size_t>(nj);
  if (in.transfer_poses->positions.size() != need || in.refined_poses->positions.size() != need)
    return error(ErrorCode::kInvalidArgument,
                 "measure_constraints: poses must have " + std::to_string(need) + " positions (frames x joints)");
  if (!in.reports.empty() && static_cast<long long>(in.reports.size()) != frames)
    return error(ErrorCode::kInvalidArgument, "measure_constraints: reports: size " +
                                                  std::to_string(in.reports.size()) + ", need 0 or " +
                                                  std::to_string(frames));
  ConstraintMetrics m;
  const Poses& after = *in.refined_poses;
  double by_type[4] = {-1, -1, -1, -1};
  double deviation_sum = 0;
  long long deviation_count = 0;
  long long iteration_sum = 0;
  std::set<JointIndex> constrained_joints;
  for (const Constraint& c : cc.constraints())
    for (JointIndex j : c.joints) constrained_joints.insert(j);
  for (long long f = 0; f < frames; ++f) {
    const std::span<const FrameTerm> terms = cc.terms(f);
    if (terms.empty()) continue;
    ++m.constrained_frames;
    for (const FrameTerm& t : terms) {
      const Vec3& x = after.position(f, t.joint);
      const double e = t.kind == TermKind::kPoint ? (x - t.target).norm() : std::max(0.0, t.level - t.normal.dot(x));
      if (t.kind == TermKind::kAbove) m.max_floor_penetration = std::max(m.max_floor_penetration, e);
      const auto ti = static_cast<size_t>(t.type);
      by_type[ti] = std::max(by_type[ti], t.ramp >= 1.0 ? e : 0.0);
      if (t.ramp >= 1.0) m.max_residual = std::max(m.max_residual, e);
    }
    deviation_count += nj;
    if (!in.reports.empty()) {
      const SolveReport& r = in.reports[static_cast<size_t>(f)];
      deviation_sum += r.deviation_sum_deg;
      m.max_deviation_deg = std::max(m.max_deviation_deg, r.max_deviation_deg);
      iteration_sum += r.iterations;
      m.max_iterations = std::max(m.max_iterations, r.iterations);
      m.non_converged_frames += r.converged ? 0 : 1;
    }
  }
  for (int t = 0; t < 4; ++t) {
    if (by_type[t] >= 0)
      m.max_residual_by_type.emplace_back(constraint_type_name(static_cast<ConstraintType>(t)), by_type[t]);
  }
  if (deviation_count > 0) m.mean_deviation_deg = deviation_sum / static_cast<double>(deviation_count);
  if (m.constrained_frames > 0)
    m.mean_iterations = static_cast<double>(iteration_sum) / static_cast<double>(m.constrained_frames);
  m.foot_skate_before = foot_skate(cc, *in.transfer_poses);
  m.foot_skate_after = foot_skate(cc, after);
  double ratio = constrained_joints.empty() ? 1.0 : 0.0;
  for (JointIndex j : constrained_joints) {
    const double before = max_acceleration(*in.transfer_poses, frames, j);
    const double aft = max_acceleration(after, frames, j);
    ratio = std::max(ratio, before > 0 ? aft / before : (aft > 0 ? INFINITY : 1.0));
  }
  m.jitter_ratio = ratio;
  return m;
}

}  // namespace motionmill
