#include "engine/motion/motion.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>

#include <tbb/parallel_for.h>

namespace motionmill {

namespace {

// Fills in parallel blocks: on a long clip the fill is the arrays' first touch, whose page
// faults dominate it (a 200k-frame clip's rotations are 198 MB), and they then run on
// every core instead of one.
template <class T>
void fill_in_parallel(LargeVector<T>& values, size_t n, const T& value) {
  values.resize(n);
  constexpr size_t kBlock = size_t{1} << 16;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, kBlock), [&](const tbb::blocked_range<size_t>& r) {
    std::fill(values.begin() + static_cast<std::ptrdiff_t>(r.begin()),
              values.begin() + static_cast<std::ptrdiff_t>(r.end()), value);
  });
}

}  // namespace

Motion make_rest_motion(const Skeleton& skeleton, long long num_frames, double fps) {
  Motion m;
  m.fps = fps;
  m.num_joints = skeleton.num_joints();
  fill_in_parallel(m.root_translations, static_cast<size_t>(num_frames),
                   skeleton.num_joints() > 0 ? Vec3(skeleton.offset(0)) : Vec3(Vec3::Zero()));
  fill_in_parallel(m.local_rotations, static_cast<size_t>(num_frames * m.num_joints), Quat(Quat::Identity()));
  return m;
}

namespace {

// 1 when any value of `m` might fail validate_motion's value checks (never 0 for one that
// does). Boolean OR reductions and quiet comparisons only, so each loop vectorises.
bool has_suspect_values(const Motion& m) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double),
                "the scans read Vec3 / Quat arrays as packed doubles");
  // Flags are 64-bit integers, not bools: GCC 12 does not vectorise a bool reduction next
  // to double lanes. x - x is 0 for finite x and NaN for inf / NaN (`==` is quiet).
  std::int64_t suspect = 0;
  const auto scan_vectors = [&](const LargeVector<Vec3>& values) {
    const double* p = values.empty() ? nullptr : values.front().data();
    const size_t n = 3 * values.size();
    std::int64_t bad = 0;
    for (size_t i = 0; i < n; ++i) bad |= (p[i] - p[i] == 0.0) ? 0 : 1;
    suspect |= bad;
  };
  scan_vectors(m.root_translations);
  scan_vectors(m.joint_translations);
  // | |q| - 1 | <= 1e-6 is |q|^2 within [(1 - 1e-6)^2, (1 + 1e-6)^2]; the band below is
  // narrower by 1e-9 of the tolerance each side, far more than the rounding of |q|^2 or
  // sqrt. A NaN or infinite component makes the squared norm NaN or inf: outside.
  constexpr double kLow = (1.0 - 0.999999999e-6) * (1.0 - 0.999999999e-6);
  constexpr double kHigh = (1.0 + 0.999999999e-6) * (1.0 + 0.999999999e-6);
  const double* q = m.local_rotations.empty() ? nullptr : m.local_rotations.front().coeffs().data();
  const size_t num_quats = m.local_rotations.size();
  std::int64_t bad = 0;
  for (size_t i = 0; i < num_quats; ++i) {
    const double* c = q + 4 * i;
    const double n2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3];
    bad |= (static_cast<int>(std::isgreaterequal(n2, kLow)) & static_cast<int>(std::islessequal(n2, kHigh))) != 0 ? 0 : 1;
  }
  return (suspect | bad) != 0;
}

}  // namespace

Status validate_motion(const Skeleton& skeleton, const Motion& m) {
  const auto fail = [](std::string msg, long long frame = -1, std::string joint = {}) {
    ErrorContext ctx;
    ctx.frame = frame;
    ctx.joint = std::move(joint);
    return Status(ErrorCode::kNumeric, std::move(msg), std::move(ctx));
  };
  if (m.num_joints != skeleton.num_joints())
    return fail("motion has " + std::to_string(m.num_joints) + " joints, skeleton has " +
                std::to_string(skeleton.num_joints()));
  if (!(m.fps > 0.0) || !std::isfinite(m.fps)) return fail("frame rate must be positive and finite");
  const size_t f = static_cast<size_t>(m.num_frames());
  const size_t j = static_cast<size_t>(m.num_joints);
  if (m.local_rotations.size() != f * j)
    return fail("local_rotations has " + std::to_string(m.local_rotations.size()) + " entries, need " +
                std::to_string(f * j) + " (frames x joints)");
  if (!m.joint_translations.empty() && m.joint_translations.size() != f * j)
    return fail("joint_translations has " + std::to_string(m.joint_translations.size()) +
                " entries, need " + std::to_string(f * j));
  if (!m.translation_animated.empty() && m.translation_animated.size() != j)
    return fail("translation_animated has " + std::to_string(m.translation_animated.size()) +
                " entries, need " + std::to_string(j));
  // One branch-free pass over all values decides whether the motion is clean (the normal
  // case: this runs on every clip, twice). Only when it is not do the exact checks below
  // run, in the original order, to name the first or worst offender. The pass flags
  // every value the exact checks reject: non-finite components, and quaternions whose
  // squared norm lies outside a band slightly narrower than |q| within 1e-6 (so a
  // borderline one is decided by the exact test, which computes |q| as before).
  if (!has_suspect_values(m)) return {};
  for (size_t i = 0; i < f; ++i) {
    if (!m.root_translations[i].allFinite())
      return fail("root translation is not finite", static_cast<long long>(i), skeleton.joint_name(0));
  }
  double worst = 0.0;
  size_t worst_index = 0;
  for (size_t i = 0; i < m.local_rotations.size(); ++i) {
    const Quat& q = m.local_rotations[i];
    const double dev = q.coeffs().allFinite() ? std::abs(q.norm() - 1.0) : INFINITY;
    if (dev > worst) {
      worst = dev;
      worst_index = i;
    }
  }
  if (worst > 1e-6) {
    std::ostringstream msg;
    msg << "rotation not unit length (|q| = " << m.local_rotations[worst_index].norm() << ")";
    return fail(msg.str(), static_cast<long long>(worst_index / j),
                skeleton.joint_name(static_cast<JointIndex>(worst_index % j)));
  }
  for (size_t i = 0; i < m.joint_translations.size(); ++i) {
    if (!m.joint_translations[i].allFinite())
      return fail("joint translation is not finite", static_cast<long long>(i / j),
                  skeleton.joint_name(static_cast<JointIndex>(i % j)));
  }
  return {};
}

Motion slice_motion(const Motion& m, FrameRange range) {
  Motion out;
  out.fps = m.fps;
  out.num_joints = m.num_joints;
  out.translation_animated = m.translation_animated;
  const auto b = static_cast<size_t>(range.first), e = static_cast<size_t>(range.end());
  const auto j = static_cast<size_t>(m.num_joints);
  out.root_translations.assign(m.root_translations.begin() + static_cast<long>(b),
                               m.root_translations.begin() + static_cast<long>(e));
  out.local_rotations.assign(m.local_rotations.begin() + static_cast<long>(b * j),
                             m.local_rotations.begin() + static_cast<long>(e * j));
  if (!m.joint_translations.empty())
    out.joint_translations.assign(m.joint_translations.begin() + static_cast<long>(b * j),
                                  m.joint_translations.begin() + static_cast<long>(e * j));
  return out;
}

std::vector<long long> spread_frames(long long num_frames, long long max_samples) {
  const long long samples = std::max<long long>(0, std::min(num_frames, max_samples));
  std::vector<long long> out(static_cast<size_t>(samples));
  for (long long s = 0; s < samples; ++s)
    out[static_cast<size_t>(s)] = samples == 1 ? 0 : s * (num_frames - 1) / (samples - 1);
  return out;
}

double second_difference_quantile(std::span<const Vec3> path, double q) {
  if (path.size() < 3) return 0.0;
  std::vector<double> d2(path.size() - 2);
  for (size_t f = 1; f + 1 < path.size(); ++f) d2[f - 1] = (path[f + 1] - 2.0 * path[f] + path[f - 1]).norm();
  const auto index = std::min(d2.size() - 1, static_cast<size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(d2.size())));
  const auto nth = d2.begin() + static_cast<std::ptrdiff_t>(index);
  std::nth_element(d2.begin(), nth, d2.end());
  return *nth;
}

}  // namespace motionmill
