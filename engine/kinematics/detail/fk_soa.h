#pragma once
// The batched FK kernel: kLanes frames at once, one array element per lane, so that every
// arithmetic line below is a plain loop over lanes the compiler turns into SIMD.
// The hierarchy pass is sequential over joints; lanes are independent frames.
// Templated on the scalar so that benchmarks can run the float variant.

#include <cstddef>

namespace motionmill::detail {

template <class T, int L>
struct SoaQuat {
  alignas(64) T w[L], x[L], y[L], z[L];
};
template <class T, int L>
struct SoaVec3 {
  alignas(64) T x[L], y[L], z[L];
};

// out = a * b (Hamilton).
template <class T, int L>
inline void soa_quat_mul(const SoaQuat<T, L>& a, const SoaQuat<T, L>& b, SoaQuat<T, L>& out) {
  for (int l = 0; l < L; ++l) {
    const T w = a.w[l] * b.w[l] - a.x[l] * b.x[l] - a.y[l] * b.y[l] - a.z[l] * b.z[l];
    const T x = a.w[l] * b.x[l] + a.x[l] * b.w[l] + a.y[l] * b.z[l] - a.z[l] * b.y[l];
    const T y = a.w[l] * b.y[l] - a.x[l] * b.z[l] + a.y[l] * b.w[l] + a.z[l] * b.x[l];
    const T z = a.w[l] * b.z[l] + a.x[l] * b.y[l] - a.y[l] * b.x[l] + a.z[l] * b.w[l];
    out.w[l] = w; out.x[l] = x; out.y[l] = y; out.z[l] = z;
  }
}

// out = base + q * v  (v' = v + w t + q.vec x t, t = 2 q.vec x v).
template <class T, int L>
inline void soa_rotate_add(const SoaQuat<T, L>& q, const SoaVec3<T, L>& v, const SoaVec3<T, L>& base,
                           SoaVec3<T, L>& out) {
  for (int l = 0; l < L; ++l) {
    const T tx = 2 * (q.y[l] * v.z[l] - q.z[l] * v.y[l]);
    const T ty = 2 * (q.z[l] * v.x[l] - q.x[l] * v.z[l]);
    const T tz = 2 * (q.x[l] * v.y[l] - q.y[l] * v.x[l]);
    out.x[l] = base.x[l] + v.x[l] + q.w[l] * tx + (q.y[l] * tz - q.z[l] * ty);
    out.y[l] = base.y[l] + v.y[l] + q.w[l] * ty + (q.z[l] * tx - q.x[l] * tz);
    out.z[l] = base.z[l] + v.z[l] + q.w[l] * tz + (q.x[l] * ty - q.y[l] * tx);
  }
}

// One block: local[j] (rotations) and trans[j] (local translations, offsets broadcast
// where not animated) in, global[j] and pos[j] out, for j in [0, num_joints).
// trans[0] holds the root translation.
template <class T, int L>
inline void soa_fk_block(int num_joints, const int* parents, const SoaQuat<T, L>* local,
                         const SoaVec3<T, L>* trans, SoaQuat<T, L>* global, SoaVec3<T, L>* pos) {
  global[0] = local[0];
  pos[0] = trans[0];
  for (int j = 1; j < num_joints; ++j) {
    const int p = parents[j];
    soa_rotate_add(global[p], trans[j], pos[p], pos[j]);
    soa_quat_mul(global[p], local[j], global[j]);
  }
}

}  // namespace motionmill::detail
