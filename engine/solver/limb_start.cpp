#include "engine/solver/limb_start.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/math/small_cholesky.h"
#include "engine/math/so3.h"

namespace motionmill {

namespace {

bool contains(std::span<const JointIndex> sorted, JointIndex j) {
  return std::binary_search(sorted.begin(), sorted.end(), j);
}

// World rotations of hip and knee that put the knee at `knee` and the end at `end`: from
// a pose with the hip's world rotation `hip_global` and the knee's local `knee_local`, each
// bone (`thigh`, `shin`, in its joint's frame) turned onto its new direction by the
// shortest arc.
struct HipKnee {
  Quat hip, knee;
};
HipKnee bones_onto(const Vec3& hip_pos, const Quat& hip_global, const Quat& knee_local, const Vec3& thigh,
                   const Vec3& shin, const Vec3& knee, const Vec3& end) {
  const Quat hip = (Quat::FromTwoVectors(hip_global * thigh, knee - hip_pos) * hip_global).normalized();
  const Quat swung = hip * knee_local;
  return {hip, (Quat::FromTwoVectors(swung * shin, end - knee) * swung).normalized()};
}

// The start projected onto the feasible set: the knee on its circle in the start's knee
// plane, each bone turned onto its new direction by the shortest arc.
struct LimbProjection {
  Vec3 hip_pos;
  Quat parent_global = Quat::Identity();
  Quat hip_global;             // start pose
  Quat knee_local, end_local;  // start pose
  Vec3 thigh, shin, foot;      // bone vectors in the hip's, knee's and end's frames
  Vec3 knee_start;             // the start's knee position
  Vec3 end_target, tip_target;
  bool has_tip = false;
  Quat init[3];  // prior pose of hip, knee, end

  // World rotations of hip, knee, end; false when the end target is out of reach.
  // `knee_side`, if not zero: the knee goes on the side of it (off the hip -> end axis)
  // instead of the start's.
  bool project(Quat out[3], const Vec3& knee_side = Vec3::Zero()) const {
    const double l1 = thigh.norm(), l2 = shin.norm();
    const Vec3 reach = end_target - hip_pos;
    const double d = reach.norm();
    const double margin = 1e-9 * (l1 + l2);
    if (!(d < l1 + l2 - margin && d > std::abs(l1 - l2) + margin)) return false;
    // The knee's circle: at the thigh's length from the hip and the shin's from the end.
    const Vec3 axis = reach / d;
    const double along = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
    const double radius = std::sqrt(std::max(0.0, l1 * l1 - along * along));
    const Vec3 side = knee_side.isZero() ? Vec3(knee_start - hip_pos) : knee_side;
    const Vec3 plane = side - side.dot(axis) * axis;
    const Vec3 e1 = plane.norm() > 1e-9 * l1 ? Vec3(plane.normalized()) : Vec3(axis.unitOrthogonal());
    const Vec3 knee = hip_pos + along * axis + radius * e1;
    const HipKnee turned = bones_onto(hip_pos, hip_global, knee_local, thigh, shin, knee, end_target);
    const Quat& gk = turned.knee;
    out[0] = turned.hip;
    out[1] = gk;
    if (has_tip) {
      const Quat ge0 = gk * end_local;
      out[2] = (Quat::FromTwoVectors(ge0 * foot, tip_target - end_target) * ge0).normalized();
    } else {
      out[2] = gk * init[2];  // no term turns the end: its prior optimum (one-sided terms aside)
    }
    return true;
  }
};

// The constrained problem on the feasible set itself. A state is the limb's world
// rotations; it moves only by motions that keep the targets met exactly:
//   swivel  hip and knee turn together about the hip -> end axis (the end stays put);
//   thigh   the hip turns about the thigh, the knee's world rotation stays;
//   shin    the knee turns about the shin, the end's world rotation stays;
//   foot    (with a tip) the end turns about the end -> tip axis.
// The gradient and Hessian (4 x 4 at most) of the prior along these are closed forms.
struct LimbManifold {
  const LimbProjection& f;
  Vec3 axis;  // hip -> end target, unit
  struct State {
    Quat hip, knee, end;  // world rotations
  };

  int num_params() const { return f.has_tip ? 4 : 3; }
  Vec3 knee_pos(const State& st) const { return f.hip_pos + st.hip * f.thigh; }

  // Prior residual quaternions init^-1 L per joint (canonical); the end's only with a tip.
  int offsets(const State& st, Quat q[3]) const {
    q[0] = canonical((f.init[0].conjugate() * (f.parent_global.conjugate() * st.hip)).normalized());
    q[1] = canonical((f.init[1].conjugate() * (st.hip.conjugate() * st.knee)).normalized());
    if (!f.has_tip) {
      q[2] = Quat::Identity();  // unused; set so that copies of q read no indeterminate value
      return 2;
    }
    q[2] = canonical((f.init[2].conjugate() * (st.knee.conjugate() * st.end)).normalized());
    return 3;
  }
  // The energy at `st`; its offsets are left in `q` (the next derivatives() reuse them).
  double energy(const State& st, Quat q[3]) const {
    const int joints = offsets(st, q);
    double e = 0;
    for (int j = 0; j < joints; ++j) e += 8.0 * q[j].vec().squaredNorm();
    return e;
  }
  // dE/dtheta (g) and d2E/dtheta2 (h, 4 x 4, unused rows identity) at `st`, whose
  // offsets are `q`.
  // Gradient: with local right perturbations delta_j, dE/ddelta_j = 8 w_j v_j, and a world
  // angular velocity W of joint j's frame and W' of its parent's gives delta_j = G_j^-1 u_j,
  // u_j = W - W' (u_ji per unit of coordinate i, below); so g_i = sum_j T_j . u_ji with
  // T_j = G_j 8 w_j v_j, the joint's world torque.
  // Hessian: the derivative of g along `move` (the coordinates re-based at each state, as
  // the Newton step uses them). With W_ji the frame's world angular velocity and
  // V_j = G_j v_j, d(8 w v)/ddelta = 4 (w^2 delta - v (v . delta) + w v x delta), so
  //   d g_l / d theta_i = sum_j (W_ji x T_j + 4 (w^2 u_ji - V_j (V_j . u_ji) + w V_j x u_ji)) . u_jl
  //                      + sum_j T_j . d u_jl / d theta_i,
  // the last from the thigh and shin axes turning with the swivel; then symmetrised (the
  // test checks it against forward differences of g).
  void derivatives(const State& st, const Quat q[3], Eigen::Vector4d& g, Eigen::Matrix4d& h) const {
    const int joints = f.has_tip ? 3 : 2;
    const Vec3 knee = knee_pos(st);
    const Vec3 d1 = (knee - f.hip_pos).normalized(), d2 = (f.end_target - knee).normalized();
    const Vec3 tip_axis = f.has_tip ? Vec3((f.tip_target - f.end_target).normalized()) : Vec3::Zero();
    const int n = num_params();
    const Vec3 zero = Vec3::Zero();
    // u[j][i]: swivel (hip and knee turn together about the hip -> end axis; the end's world
    // rotation stays), thigh twist, shin twist, foot twist.
    const Vec3 u[3][4] = {{axis, d1, zero, zero}, {zero, -d1, d2, zero}, {-axis, zero, -d2, tip_axis}};
    const Quat frame[3] = {st.hip, st.knee, st.end};
    Vec3 t[3], v[3];
    for (int j = 0; j < 3; ++j) {
      v[j] = j < joints ? Vec3(frame[j] * q[j].vec()) : zero;
      t[j] = j < joints ? Vec3(8.0 * q[j].w() * v[j]) : zero;
    }
    g.setZero();
    Eigen::Matrix4d raw = Eigen::Matrix4d::Zero();
    for (int i = 0; i < n; ++i) {
      Vec3 spin = zero;  // W_ji, accumulated down the chain
      for (int j = 0; j < joints; ++j) {
        g[i] += t[j].dot(u[j][i]);
        spin += u[j][i];
        const double w = q[j].w();
        const Vec3 dt =
            spin.cross(t[j]) + 4.0 * (w * w * u[j][i] - v[j] * v[j].dot(u[j][i]) + w * v[j].cross(u[j][i]));
        for (int l = 0; l < n; ++l) raw(l, i) += dt.dot(u[j][l]);
      }
    }
    const Vec3 turn1 = axis.cross(d1), turn2 = axis.cross(d2);  // d d1 / d swivel, d d2 / d swivel
    raw(1, 0) += (t[0] - t[1]).dot(turn1);
    raw(2, 0) += (t[1] - t[2]).dot(turn2);
    h = 0.5 * (raw + raw.transpose());
    for (int i = n; i < 4; ++i) h(i, i) = 1.0;
  }
  State move(const State& st, const double* d) const {
    const Vec3 knee = knee_pos(st);
    const Vec3 d1 = (knee - f.hip_pos).normalized(), d2 = (f.end_target - knee).normalized();
    auto turn = [](double angle, const Vec3& about) {  // a coordinate left at 0 turns nothing
      return angle == 0 ? Quat::Identity() : Quat(Eigen::AngleAxisd(angle, about));
    };
    const Quat swivel = turn(d[0], axis);
    State out;
    out.hip = (swivel * turn(d[1], d1) * st.hip).normalized();
    out.knee = (swivel * turn(d[2], d2) * st.knee).normalized();
    out.end = f.has_tip ? Quat((turn(d[3], (f.tip_target - f.end_target).normalized()) * st.end).normalized())
                        : Quat(out.knee * st.knee.conjugate() * st.end);  // keeps its local rotation
    return out;
  }
};

}  // namespace

std::optional<TwoBoneLimb> find_two_bone_limb(const Skeleton& s, std::span<const FrameTerm> terms,
                                              std::span<const JointIndex> variables) {
  if (variables.size() != 2 && variables.size() != 3) return std::nullopt;
  TwoBoneLimb limb;
  int points = 0;
  for (size_t i = 0; i < terms.size(); ++i) {
    if (terms[i].kind != TermKind::kPoint) continue;
    ++points;
    const JointIndex e = terms[i].joint;
    const JointIndex k = s.parent(e);
    if (k == kNoParent) continue;
    const JointIndex h = s.parent(k);
    if (h == kNoParent || !contains(variables, h) || !contains(variables, k)) continue;
    if (s.parent(h) != kNoParent && contains(variables, s.parent(h))) continue;
    limb.hip = h;
    limb.knee = k;
    limb.end = e;
    limb.end_term = static_cast<int>(i);
  }
  if (limb.end == kNoParent || points > 2) return std::nullopt;
  limb.end_is_variable = contains(variables, limb.end);
  if (variables.size() != (limb.end_is_variable ? 3u : 2u)) return std::nullopt;
  if (points == 2) {  // the other point term must be on a child of the end, which then turns
    for (size_t i = 0; i < terms.size(); ++i) {
      if (terms[i].kind != TermKind::kPoint || static_cast<int>(i) == limb.end_term) continue;
      if (s.parent(terms[i].joint) != limb.end || !limb.end_is_variable) return std::nullopt;
      limb.tip = terms[i].joint;
      limb.tip_term = static_cast<int>(i);
    }
  }
  return limb;
}

namespace {

// Step 2 of the header: damped Newton on the feasible set from `st` (prior `cost` there);
// returns the iterations.
// The prior's residuals are large (tens of degrees) and curved, so Gauss-Newton converges
// only linearly, as the full solve does; Newton converges in 2-3 steps.
int minimise_on_limb(const LimbManifold& manifold, LimbManifold::State& st, const Quat start_offsets[3],
                     double cost, bool hold_swivel = false) {
  const int n = manifold.num_params();
  Eigen::Vector4d g;
  Eigen::Matrix4d hess;
  Quat q[3] = {start_offsets[0], start_offsets[1], start_offsets[2]}, trial_q[3];
  double mu = 0;
  int iterations = 0;
  for (int it = 0; it < 30; ++it) {
    ++iterations;
    manifold.derivatives(st, q, g, hess);
    if (hold_swivel) {  // coordinate 0 out of the problem: a zero step along it
      g[0] = 0;
      hess.row(0).setZero();
      hess.col(0).setZero();
      hess(0, 0) = 1;
    }
    if (g.head(n).lpNorm<Eigen::Infinity>() < 1e-13) break;
    bool accepted = false, at_minimum = false;
    double step_norm = 0;
    for (int retry = 0; retry < 30 && !accepted; ++retry) {
      Eigen::Matrix4d damped = hess;
      for (int i = 0; i < n; ++i) damped(i, i) += mu;
      Eigen::Matrix4d factor;
      if (!cholesky_factor(damped, factor)) {  // not positive definite: damp more
        mu = std::max(1e-6, 4 * mu);
        continue;
      }
      Eigen::Vector4d step = -cholesky_solve(factor, g);
      for (int i = n; i < 4; ++i) step[i] = 0;
      // At the minimum the predicted decrease is below the energy's rounding, and no trial
      // can be accepted (measured: 2 of every 5 trials were such, each retried with more
      // damping): stop instead. Tested on an iteration's first trial only, before any
      // extra damping shrinks the step.
      if (retry == 0 && -g.dot(step) <= 1e-14 * cost) {
        at_minimum = true;
        break;
      }
      const LimbManifold::State trial = manifold.move(st, step.data());
      const double value = manifold.energy(trial, trial_q);
      if (std::isfinite(value) && value < cost) {
        accepted = true;
        step_norm = step.lpNorm<Eigen::Infinity>();
        st = trial;
        std::copy(trial_q, trial_q + 3, q);
        cost = value;
        mu *= 0.1;
        if (mu < 1e-9) mu = 0;
      } else {
        mu = std::max(1e-6, 4 * mu);
      }
    }
    // Near the minimum a step of 1e-7 leaves an error of about its square.
    if (at_minimum || !accepted || step_norm < 1e-7) break;
  }
  return iterations;
}

// Step 2b of the header: a leg whose prior is (nearly) straight has no side to bend its
// knee to, and the prior, the same for a bend in any direction, is nearly flat along the
// swivel: its minimum sits wherever small asymmetries put it, often sideways, and jumps
// between frames and between a warm and a cold start (a CMU walk onto the UE mannequin:
// the stance knee swung 15 cm across from one frame to the next where the floor lifts the
// foot). Knees bend towards the toes. The knee's side: the prior's own (its knee off its
// hip -> end line) plus the toes' (end -> tip, off that line) at the share that a 5 degree
// bend gives the prior's, so that the toes decide for a straight prior and the prior for
// a bent one. The knee goes `weight` of the way (by the swivel) from the free minimum into
// the plane of the hip -> end axis and that side, the twists settling about it: weight 1
// for a prior bent by at most 5 degrees, 0 from 20, smooth between. Only for a limb that
// stands (the end below the hip by over half its length along the up axis) with a tip.
struct KneeSide {
  double weight = 0;
  Vec3 side = Vec3::Zero();
};
// A leg: its bones `thigh` and `shin` in the hip's and the knee's frames, the prior's hip
// world rotation and knee local rotation, the toes' direction (world), the hip and end
// positions of the pose at hand.
KneeSide knee_side(const Vec3& thigh, const Vec3& shin, const Quat& prior_hip, const Quat& prior_knee,
                   const Vec3& toes_direction, const Vec3& hip_pos, const Vec3& end_pos, int up) {
  const double l1 = thigh.norm(), l2 = shin.norm();
  if (!(hip_pos[up] - end_pos[up] > 0.5 * (l1 + l2))) return {};
  const Vec3 knee = prior_hip * thigh, end = knee + prior_hip * (prior_knee * shin);  // from the hip
  const double reach = end.norm();
  if (!(reach > 1e-9 * (l1 + l2))) return {};
  const Vec3 line = end / reach;
  const double bend = std::acos(std::clamp(thigh.normalized().dot((prior_knee * shin).normalized()), -1.0, 1.0));
  constexpr double kStraight = 5.0 * std::numbers::pi / 180, kBent = 20.0 * std::numbers::pi / 180;
  const double t = std::clamp((kBent - bend) / (kBent - kStraight), 0.0, 1.0);
  if (!(t > 0)) return {};  // bent (or not a number)
  Vec3 toes = toes_direction;
  toes -= toes.dot(line) * line;
  if (!(toes.norm() > 1e-9 * l1)) return {};
  // The knee's distance off the line at a 5 degree bend (l1 l2 sin(bend) / reach).
  const double share = l1 * l2 * std::sin(kStraight) / reach;
  return {t * t * (3.0 - 2.0 * t), Vec3(knee - knee.dot(line) * line + share * toes.normalized())};
}
KneeSide knee_side(const LimbProjection& f, int up) {
  if (!f.has_tip) return {};
  return knee_side(f.thigh, f.shin, f.parent_global * f.init[0], f.init[1], f.tip_target - f.end_target, f.hip_pos,
                   f.end_target, up);
}

// The signed angle about unit `axis` that turns `from` into the plane of the axis and
// `to`, on its side (0 when either lies on the axis; `tiny`: a length).
double angle_about(const Vec3& axis, Vec3 from, Vec3 to, double tiny) {
  from -= from.dot(axis) * axis;
  to -= to.dot(axis) * axis;
  if (!(from.norm() > tiny && to.norm() > tiny)) return 0;
  return std::atan2(axis.dot(from.cross(to)), from.dot(to));
}

// Step 3 of the header, on the local rotations `out` of the constrained minimum `st`:
// there grad P + C^T nu = 0 (C: the point rows' Jacobian in the local right perturbations
// of hip, knee, end), so nu = -(C C^T)^-1 C grad P, the offset c = nu / (2 lambda w) per
// term, and the pose moves by the least-norm delta with C delta = c (first order; the
// offset is ~1e-5 of the leg). Weights > 0. False (out untouched) when C C^T is not
// positive definite even with its damping: a degenerate or non-finite limb.
bool soft_offset(const LimbManifold& manifold, const LimbManifold::State& st, double lambda, double end_weight,
                 double tip_weight, Quat out[3]) {
  const LimbProjection& f = manifold.f;
  const Vec3 x_joint[3] = {f.hip_pos, manifold.knee_pos(st), f.end_target};
  const Quat g_joint[3] = {st.hip, st.knee, st.end};
  const int rows = f.has_tip ? 6 : 3, cols = f.has_tip ? 9 : 6;
  Eigen::Matrix<double, 6, 9> c = Eigen::Matrix<double, 6, 9>::Zero();
  for (int r = 0; r < rows / 3; ++r) {
    const Vec3 x = r == 0 ? f.end_target : f.tip_target;
    for (int j = 0; j < (r == 0 ? 2 : 3); ++j) {  // d x / d delta_j = -[x - x_j]_x G_j
      const Mat3 rot = g_joint[j].toRotationMatrix();
      for (int i = 0; i < 3; ++i) c.block<3, 1>(3 * r, 3 * j + i) = rot.col(i).cross(x - x_joint[j]);
    }
  }
  Eigen::Matrix<double, 9, 1> grad = Eigen::Matrix<double, 9, 1>::Zero();
  for (int j = 0; j < cols / 3; ++j) {
    const Quat q = canonical((f.init[j].conjugate() * out[j]).normalized());
    grad.segment<3>(3 * j) = 8.0 * q.w() * q.vec();
  }
  // lazyProduct: a 6 x 9 by 9 x 6 product is past Eigen's size for coefficient-based
  // products, and its general GEMM (packing included) was slower than the plain loops.
  Eigen::Matrix<double, 6, 6> cct = c.lazyProduct(c.transpose());
  const double damping = 1e-12 * cct.trace() / rows;  // the rigid foot makes one row redundant
  for (int i = 0; i < 6; ++i) cct(i, i) += i < rows ? damping : 1.0;
  Eigen::Matrix<double, 6, 6> factor;
  if (!cholesky_factor(cct, factor)) return false;  // a degenerate or non-finite limb
  Eigen::Matrix<double, 6, 1> offset = -cholesky_solve(factor, Eigen::Matrix<double, 6, 1>(c * grad));  // nu
  for (int i = 0; i < rows; ++i) offset[i] /= 2.0 * lambda * (i < 3 ? end_weight : tip_weight);
  const Eigen::Matrix<double, 9, 1> delta = c.transpose() * cholesky_solve(factor, offset);
  for (int j = 0; j < cols / 3; ++j) out[j] = (out[j] * so3_exp(delta.segment<3>(3 * j))).normalized();
  return true;
}

// The limb's fixed data from the frame's pose and terms; nullopt for a degenerate limb
// (zero-length bone, tip target on the end target).
std::optional<LimbProjection> make_projection(const Skeleton& s, const TwoBoneLimb& limb,
                                              std::span<const FrameTerm> terms,
                                              std::span<const Quat> initial_rotations, std::span<const Quat> global,
                                              std::span<const Vec3> pos, std::span<const Quat> local_rotations) {
  const auto h = static_cast<size_t>(limb.hip), k = static_cast<size_t>(limb.knee), e = static_cast<size_t>(limb.end);
  LimbProjection f;
  f.hip_pos = pos[h];
  const JointIndex p = s.parent(limb.hip);
  if (p != kNoParent) f.parent_global = global[static_cast<size_t>(p)];
  f.hip_global = global[h];
  f.knee_local = local_rotations[k];
  f.end_local = local_rotations[e];
  f.thigh = global[h].conjugate() * (pos[k] - pos[h]);
  f.shin = global[k].conjugate() * (pos[e] - pos[k]);
  f.knee_start = pos[k];
  f.end_target = terms[static_cast<size_t>(limb.end_term)].target;
  f.has_tip = limb.tip != kNoParent;
  if (f.has_tip) {
    f.foot = global[e].conjugate() * (pos[static_cast<size_t>(limb.tip)] - pos[e]);
    f.tip_target = terms[static_cast<size_t>(limb.tip_term)].target;
    if (f.foot.norm() == 0 || (f.tip_target - f.end_target).norm() == 0) return std::nullopt;
  }
  if (!(f.thigh.norm() > 0 && f.shin.norm() > 0)) return std::nullopt;
  f.init[0] = initial_rotations[h];
  f.init[1] = initial_rotations[k];
  f.init[2] = initial_rotations[e];
  return f;
}

}  // namespace

bool limb_minimum(const Skeleton& s, const TwoBoneLimb& limb, std::span<const FrameTerm> terms, double lambda,
                  std::span<const Quat> initial_rotations, std::span<const Quat> global, std::span<const Vec3> pos,
                  std::span<Quat> local_rotations, int& out_iterations, bool knee_towards_toes, bool* out_turned) {
  out_iterations = 0;
  if (out_turned != nullptr) *out_turned = false;
  const std::optional<LimbProjection> projection =
      make_projection(s, limb, terms, initial_rotations, global, pos, local_rotations);
  if (!projection) return false;
  const LimbProjection& f = *projection;
  const double end_weight = terms[static_cast<size_t>(limb.end_term)].weight;
  const double tip_weight = f.has_tip ? terms[static_cast<size_t>(limb.tip_term)].weight : 1.0;

  // 1. The start projected onto the feasible set (a straight leg's knee towards the toes,
  // 2b); 2. Newton there, the swivel held where 2b sets it.
  // Feet only: a plant's limb is a leg (a pinned hand's elbow bends away from its fingers).
  const bool planted = terms[static_cast<size_t>(limb.end_term)].type == ConstraintType::kPlant;
  const KneeSide side = knee_towards_toes && planted ? knee_side(f, axis_index(s.up_axis())) : KneeSide{};
  if (out_turned != nullptr) *out_turned = side.weight > 0;
  Quat start[3];
  if (!f.project(start, side.weight == 1 ? side.side : Vec3::Zero())) return false;  // out of reach
  const LimbManifold manifold{f, (f.end_target - f.hip_pos).normalized()};
  LimbManifold::State st{start[0], start[1], start[2]};
  Quat offsets[3];
  double cost = manifold.energy(st, offsets);
  if (!std::isfinite(cost)) return false;
  out_iterations = minimise_on_limb(manifold, st, offsets, cost, /*hold_swivel=*/side.weight == 1);
  if (side.weight > 0 && side.weight < 1) {  // part of the way from the free minimum
    const double swivel = angle_about(manifold.axis, manifold.knee_pos(st) - f.hip_pos, side.side, 1e-9 * f.thigh.norm());
    const double d[4] = {side.weight * swivel, 0, 0, 0};
    st = manifold.move(st, d);
    cost = manifold.energy(st, offsets);
    if (!std::isfinite(cost)) return false;
    out_iterations += minimise_on_limb(manifold, st, offsets, cost, /*hold_swivel=*/true);
  }
  Quat out[3] = {(f.parent_global.conjugate() * st.hip).normalized(), (st.hip.conjugate() * st.knee).normalized(),
                 f.has_tip ? Quat((st.knee.conjugate() * st.end).normalized()) : f.init[2]};
  // 3. Soft: the penalty minimum lies off the targets by the multipliers over 2 lambda weight.
  if (lambda > 0 && end_weight > 0 && tip_weight > 0 && !soft_offset(manifold, st, lambda, end_weight, tip_weight, out))
    return false;

  for (const Quat& q : out)
    if (!std::isfinite(q.w()) || !std::isfinite(q.x()) || !std::isfinite(q.y()) || !std::isfinite(q.z()))
      return false;
  const auto h = static_cast<size_t>(limb.hip), k = static_cast<size_t>(limb.knee), e = static_cast<size_t>(limb.end);
  local_rotations[h] = out[0];
  local_rotations[k] = out[1];
  if (limb.end_is_variable) local_rotations[e] = out[2];
  return true;
}

bool turn_knees_towards_toes(const Skeleton& s, std::span<const FrameTerm> terms,
                             std::span<const JointIndex> variables, std::span<const Quat> initial_rotations,
                             std::span<const Quat> global, std::span<const Vec3> pos, std::span<Quat> local_rotations) {
  const int up = axis_index(s.up_axis());
  bool turned = false;
  for (const JointIndex e : variables) {
    const JointIndex k = s.parent(e);
    const JointIndex h = k == kNoParent ? kNoParent : s.parent(k);
    if (h == kNoParent || !contains(variables, k) || !contains(variables, h)) continue;
    if (s.parent(h) != kNoParent && contains(variables, s.parent(h))) continue;  // a longer chain
    // The terms: on the end or below it (the foot), none elsewhere on the leg (the knee moves).
    JointIndex tip = kNoParent;
    bool foot_only = true;
    for (const FrameTerm& t : terms) {
      if (!s.is_ancestor_or_self(h, t.joint)) continue;
      if (!s.is_ancestor_or_self(e, t.joint)) foot_only = false;
      if (t.kind == TermKind::kPoint && t.type == ConstraintType::kPlant && s.parent(t.joint) == e) tip = t.joint;
    }
    if (!foot_only || tip == kNoParent) continue;
    const auto hu = static_cast<size_t>(h), ku = static_cast<size_t>(k), eu = static_cast<size_t>(e);
    const Vec3 thigh = global[hu].conjugate() * (pos[ku] - pos[hu]);
    const Vec3 shin = global[ku].conjugate() * (pos[eu] - pos[ku]);
    const Quat parent = s.parent(h) == kNoParent ? Quat::Identity() : global[static_cast<size_t>(s.parent(h))];
    const KneeSide side = knee_side(thigh, shin, parent * initial_rotations[hu], initial_rotations[ku],
                                    pos[static_cast<size_t>(tip)] - pos[eu], pos[hu], pos[eu], up);
    if (!(side.weight > 0)) continue;
    const Vec3 axis = (pos[eu] - pos[hu]).normalized();
    const double angle = side.weight * angle_about(axis, pos[ku] - pos[hu], side.side, 1e-9 * thigh.norm());
    if (angle == 0 || !std::isfinite(angle)) continue;
    // The knee turned about the line; thigh and shin onto their new directions by the
    // shortest arcs (as step 1 projects: a swivel of the whole leg would twist the thigh,
    // and the knee's hinge with it, by the same angle); the end keeps its world rotation.
    const Vec3 knee = pos[hu] + Quat(Eigen::AngleAxisd(angle, axis)) * (pos[ku] - pos[hu]);
    const HipKnee leg = bones_onto(pos[hu], global[hu], local_rotations[ku], thigh, shin, knee, pos[eu]);
    local_rotations[hu] = (parent.conjugate() * leg.hip).normalized();
    local_rotations[ku] = (leg.hip.conjugate() * leg.knee).normalized();
    local_rotations[eu] = (leg.knee.conjugate() * global[eu]).normalized();
    turned = true;
  }
  return turned;
}

std::optional<LimbDerivatives> limb_derivatives_at_start(const Skeleton& s, const TwoBoneLimb& limb,
                                                         std::span<const FrameTerm> terms,
                                                         std::span<const Quat> initial_rotations,
                                                         std::span<const Quat> global, std::span<const Vec3> pos,
                                                         std::span<const Quat> local_rotations, double step) {
  const std::optional<LimbProjection> f =
      make_projection(s, limb, terms, initial_rotations, global, pos, local_rotations);
  Quat start[3];
  if (!f || !f->project(start)) return std::nullopt;
  const LimbManifold manifold{*f, (f->end_target - f->hip_pos).normalized()};
  const LimbManifold::State st{start[0], start[1], start[2]};
  LimbDerivatives out;
  out.params = manifold.num_params();
  Quat q[3];
  manifold.offsets(st, q);
  manifold.derivatives(st, q, out.gradient, out.hessian);
  out.differenced = Eigen::Matrix4d::Identity();
  for (int i = 0; i < out.params; ++i) {
    double d[4] = {0, 0, 0, 0};
    d[i] = step;
    Eigen::Vector4d g;
    Eigen::Matrix4d unused;
    const LimbManifold::State moved = manifold.move(st, d);
    Quat moved_q[3];
    manifold.offsets(moved, moved_q);
    manifold.derivatives(moved, moved_q, g, unused);
    for (int j = 0; j < out.params; ++j) out.differenced(j, i) = (g[j] - out.gradient[j]) / step;
  }
  return out;
}

}  // namespace motionmill
