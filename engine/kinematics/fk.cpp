#include "engine/kinematics/fk.h"

#include <cassert>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "engine/kinematics/detail/fk_soa.h"
#include "engine/math/quat_transpose.h"

namespace motionmill {

void forward_kinematics_frame(const Skeleton& skeleton, std::span<const Quat> local,
                              const Vec3& root_translation, std::span<const Vec3> local_translations,
                              std::span<Quat> out_global, std::span<Vec3> out_pos) {
  const int n = skeleton.num_joints();
  assert(static_cast<int>(local.size()) >= n && static_cast<int>(out_global.size()) >= n &&
         static_cast<int>(out_pos.size()) >= n);
  const bool has_t = !local_translations.empty();
  out_global[0] = local[0];
  out_pos[0] = root_translation;
  for (int j = 1; j < n; ++j) {
    const auto ju = static_cast<size_t>(j);
    const auto p = static_cast<size_t>(skeleton.parent(j));
    const Vec3& o = has_t ? local_translations[ju] : skeleton.offset(j);
    out_pos[ju] = out_pos[p] + out_global[p] * o;
    out_global[ju] = out_global[p] * local[ju];
  }
}

std::vector<Vec3> positions_of_global_pose(const Skeleton& skeleton, std::span<const Quat> global) {
  const auto n = static_cast<size_t>(skeleton.num_joints());
  assert(global.size() >= n);
  std::vector<Vec3> x(n);
  for (JointIndex j = 0; j < skeleton.num_joints(); ++j) {
    const JointIndex p = skeleton.parent(j);
    const auto pu = static_cast<size_t>(p);
    x[static_cast<size_t>(j)] = p == kNoParent ? skeleton.offset(j) : Vec3(x[pu] + global[pu] * skeleton.offset(j));
  }
  return x;
}

namespace {

using SoaQuat4 = detail::SoaQuat<double, 4>;
using SoaVec4 = detail::SoaVec3<double, 4>;

#if defined(__AVX2__)
// (The world rotations go out by lanes_to_quats, four 32-byte stores. Written element by
// element, each element load of lanes just stored by a 32-byte store stalled store
// forwarding; an earlier measurement had the transposes 10% slower, before the lanes were
// cache-line aligned.)
// Lanes into four positions (24 bytes each: a 16-byte and an 8-byte store, nothing past them).
inline void lanes_to_positions(const SoaVec4& p, Vec3& a, Vec3& b, Vec3& c, Vec3& d) {
  const __m256d x = _mm256_loadu_pd(p.x), y = _mm256_loadu_pd(p.y);
  const __m256d xy_02 = _mm256_unpacklo_pd(x, y), xy_13 = _mm256_unpackhi_pd(x, y);  // x0 y0 x2 y2 / x1 y1 x3 y3
  _mm_storeu_pd(a.data(), _mm256_castpd256_pd128(xy_02));
  _mm_storeu_pd(b.data(), _mm256_castpd256_pd128(xy_13));
  _mm_storeu_pd(c.data(), _mm256_extractf128_pd(xy_02, 1));
  _mm_storeu_pd(d.data(), _mm256_extractf128_pd(xy_13, 1));
  a.z() = p.z[0];
  b.z() = p.z[1];
  c.z() = p.z[2];
  d.z() = p.z[3];
}
#endif

Status check_fk_args(const Skeleton& skeleton, const Motion& motion, FrameRange range,
                     size_t rot_size, size_t pos_size) {
  if (motion.num_joints != skeleton.num_joints())
    return error(ErrorCode::kInvalidArgument, "motion has " + std::to_string(motion.num_joints) +
                                                  " joints, skeleton has " +
                                                  std::to_string(skeleton.num_joints()));
  if (range.first < 0 || range.count < 0 || range.end() > motion.num_frames())
    return error(ErrorCode::kInvalidArgument,
                 "frame range [" + std::to_string(range.first) + ", " + std::to_string(range.end()) +
                     ") outside the motion's " + std::to_string(motion.num_frames()) + " frames");
  const size_t need = static_cast<size_t>(range.count) * static_cast<size_t>(skeleton.num_joints());
  if (rot_size != 0 && rot_size < need)
    return error(ErrorCode::kInvalidArgument, "out_global_rotations: size " + std::to_string(rot_size) +
                                                  ", need " + std::to_string(need) + " (frames x joints)");
  if (pos_size != 0 && pos_size < need)
    return error(ErrorCode::kInvalidArgument, "out_positions: size " + std::to_string(pos_size) +
                                                  ", need " + std::to_string(need) + " (frames x joints)");
  return {};
}
}  // namespace

Status forward_kinematics(const Skeleton& skeleton, const Motion& motion, FrameRange range,
                          std::span<Quat> out_global, std::span<Vec3> out_pos) {
  MOTIONMILL_RETURN_IF_ERROR(check_fk_args(skeleton, motion, range, out_global.size(), out_pos.size()));
  const auto n = static_cast<size_t>(skeleton.num_joints());
  std::vector<Quat> rot_scratch(out_global.empty() ? n : 0);
  std::vector<Vec3> pos_scratch(out_pos.empty() ? n : 0);
  for (long long i = 0; i < range.count; ++i) {
    const long long f = range.first + i;
    const size_t o = static_cast<size_t>(i) * n;
    std::span<Quat> g = out_global.empty() ? std::span<Quat>(rot_scratch) : out_global.subspan(o, n);
    std::span<Vec3> p = out_pos.empty() ? std::span<Vec3>(pos_scratch) : out_pos.subspan(o, n);
    forward_kinematics_frame(skeleton, motion.frame_rotations(f), motion.root_translations[static_cast<size_t>(f)],
                             motion.frame_translations(f), g, p);
  }
  return {};
}

Status forward_kinematics_batched(const Skeleton& skeleton, const Motion& motion, FrameRange range,
                                  std::span<Quat> out_global, std::span<Vec3> out_pos) {
  MOTIONMILL_RETURN_IF_ERROR(check_fk_args(skeleton, motion, range, out_global.size(), out_pos.size()));
  constexpr int L = 4;  // doubles per AVX2 register
  using SQ = SoaQuat4;
  using SV = SoaVec4;
  const int n = skeleton.num_joints();
  const auto nu = static_cast<size_t>(n);
  std::vector<SQ> local(nu), global(nu);
  std::vector<SV> trans(nu), pos(nu);
  const bool has_t = motion.has_joint_translations();
  // Offsets broadcast once; only animated translations change per block.
  for (int j = 1; j < n; ++j) {
    for (int l = 0; l < L; ++l) {
      trans[static_cast<size_t>(j)].x[l] = skeleton.offset(j).x();
      trans[static_cast<size_t>(j)].y[l] = skeleton.offset(j).y();
      trans[static_cast<size_t>(j)].z[l] = skeleton.offset(j).z();
    }
  }
  for (long long b = 0; b < range.count; b += L) {
    const int lanes = static_cast<int>(std::min<long long>(L, range.count - b));
    [[maybe_unused]] const bool full = lanes == L;
    // AoS -> SoA; padding lanes are identity / zero so no garbage reaches the math.
    for (int j = 0; j < n; ++j) {
      SQ& q = local[static_cast<size_t>(j)];
#if defined(__AVX2__)
      if (full) {
        const long long f = range.first + b;
        quats_to_lanes(motion.rotation(f, j), motion.rotation(f + 1, j), motion.rotation(f + 2, j),
                       motion.rotation(f + 3, j), q.x, q.y, q.z, q.w);
        continue;
      }
#endif
      for (int l = 0; l < L; ++l) {
        if (l < lanes) {
          const Quat& src = motion.rotation(range.first + b + l, j);
          q.w[l] = src.w(); q.x[l] = src.x(); q.y[l] = src.y(); q.z[l] = src.z();
        } else {
          q.w[l] = 1; q.x[l] = 0; q.y[l] = 0; q.z[l] = 0;
        }
      }
    }
    for (int l = 0; l < L; ++l) {
      const Vec3 t = l < lanes ? motion.root_translations[static_cast<size_t>(range.first + b + l)] : Vec3::Zero();
      trans[0].x[l] = t.x(); trans[0].y[l] = t.y(); trans[0].z[l] = t.z();
    }
    if (has_t) {
      for (int j = 1; j < n; ++j) {
        SV& t = trans[static_cast<size_t>(j)];
        for (int l = 0; l < L; ++l) {
          const Vec3 v = l < lanes ? motion.frame_translations(range.first + b + l)[static_cast<size_t>(j)]
                                   : skeleton.offset(j);
          t.x[l] = v.x(); t.y[l] = v.y(); t.z[l] = v.z();
        }
      }
    }
    detail::soa_fk_block<double, L>(n, skeleton.parents().data(), local.data(), trans.data(), global.data(),
                                    pos.data());
    // SoA -> AoS: a full block by shuffles, a partial one element-wise.
    bool positions_done = out_pos.empty(), rotations_done = out_global.empty();  // nothing to write: done
#if defined(__AVX2__)
    if (full && !positions_done) {
      const size_t o = static_cast<size_t>(b) * nu;
      for (size_t ju = 0; ju < nu; ++ju)
        lanes_to_positions(pos[ju], out_pos[o + ju], out_pos[o + nu + ju], out_pos[o + 2 * nu + ju],
                           out_pos[o + 3 * nu + ju]);
      positions_done = true;
    }
    if (full && !rotations_done) {
      const size_t o = static_cast<size_t>(b) * nu;
      for (size_t ju = 0; ju < nu; ++ju) {
        const SQ& g = global[ju];
        lanes_to_quats(g.x, g.y, g.z, g.w, out_global[o + ju], out_global[o + nu + ju], out_global[o + 2 * nu + ju],
                       out_global[o + 3 * nu + ju]);
      }
      rotations_done = true;
    }
#endif
    if (!positions_done || !rotations_done) {
      for (int l = 0; l < lanes; ++l) {
        const size_t o = static_cast<size_t>(b + l) * nu;
        for (int j = 0; j < n; ++j) {
          const auto ju = static_cast<size_t>(j);
          if (!rotations_done)
            out_global[o + ju] = Quat(global[ju].w[l], global[ju].x[l], global[ju].y[l], global[ju].z[l]);
          if (!positions_done) out_pos[o + ju] = Vec3(pos[ju].x[l], pos[ju].y[l], pos[ju].z[l]);
        }
      }
    }
  }
  return {};
}

Poses compute_poses(const Skeleton& skeleton, const Motion& motion) {
  Poses poses;
  poses.num_joints = skeleton.num_joints();
  const size_t total = static_cast<size_t>(motion.num_frames()) * static_cast<size_t>(skeleton.num_joints());
  poses.global_rotations.resize(total);
  poses.positions.resize(total);
  const Status st = forward_kinematics_batched(skeleton, motion, {0, motion.num_frames()},
                                               poses.global_rotations, poses.positions);
  assert(st.ok());
  (void)st;
  return poses;
}

}  // namespace motionmill
