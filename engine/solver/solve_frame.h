#pragma once
// Per-frame refinement (DESIGN §1 objective, §5 solver). For one frame, minimises
//   E = sum_k ||R^_k - R_k||_F^2 + lambda * sum_c weight_c * ||e_c||^2
// over local rotation updates R^_k = R_k * exp(delta_k) of the joints that are strict
// ancestors of a constrained joint, up to and including the term's chain_root when it has
// one (3 numbers each), plus, optionally, the root
// translation t^ = t + dt (prior root_translation_weight / size^2 * ||dt||^2,
// size = skeleton_size, the largest rest extent).
// R_k are the frame's transferred (input) rotations; every R^ stays a rotation.
//
// Methods: Levenberg-Marquardt solved in constraint space (Woodbury: the prior Hessian is
// block diagonal 3x3, so each step is one m x m Cholesky, m = residual rows), or gradient
// descent with a backtracking (Armijo) line search (the seed's method, a baseline).
// Modes: soft = penalty; hard = augmented Lagrangian (each outer step shifts the targets
// by the accumulated residual, i.e. multiplier / (lambda weight)), stopping when every
// residual is below residual_tolerance or after max_outer_iterations (unreachable: the
// pose as close as the body allows, residual reported, converged = false).
//
// Jacobian of a world point y below joint k w.r.t. delta_k (right perturbation of the
// local rotation): J = -[y - x_k]_x * G_k, G_k the world rotation of k (x_j depends on
// strict ancestors of j only). Prior residual 2 sqrt(2) vec(q), q = canonical(R_k^-1 R^_k),
// since ||R^ - R||_F^2 = 8 sin^2(theta / 2); its Jacobian is sqrt(2) (w I + [vec q]_x).
//
// Terms that share no variable, and none of whose joints hangs below another's variable
// (e.g. one plant per leg, each limited to its leg), are solved as separate problems, in
// order of their first term: the objective is their sum, and each stops on its own (the
// report: iterations of the slowest, costs summed).
// A planted leg (limb_start.h) starts from the exact minimum over the poses that meet its
// targets; when no one-sided term is active there, that pose is the result.
// Only the variables and constrained joints are re-posed per step (FK of the moving joints).
//
// Determinism: the result depends only on the frame's own inputs. No allocation: all
// buffers live in a SolveWorkspace sized once. A frame whose initial cost is 0 (no term
// violated) is returned untouched, bit for bit.

#include <span>

#include <Eigen/Core>

#include "engine/constraints/frame_term.h"
#include "engine/core/status.h"
#include "engine/skeleton/skeleton.h"
#include "engine/solver/solver_options.h"

namespace motionmill {

// Buffers of the per-frame solve for one skeleton and up to `max_rows` residual rows.
// Not thread-safe: one per thread (or per parallel chunk).
class SolveWorkspace {
 public:
  SolveWorkspace() = default;
  SolveWorkspace(const Skeleton& skeleton, int max_rows);
  // True when sized for this many joints and rows.
  bool fits(int num_joints, int rows) const { return num_joints == num_joints_ && rows <= max_rows_; }
  int num_joints() const { return num_joints_; }
  int max_rows() const { return max_rows_; }
  double length_scale() const { return height_; }  // skeleton_size, for the translation prior

 private:
  friend struct SolveFrameAccess;
  friend Status solve_frame(const Skeleton&, std::span<const FrameTerm>, const SolverOptions&, std::span<Quat>,
                            Vec3&, std::span<const Vec3>, SolveWorkspace&, SolveReport&, std::span<const Quat>);
  int num_joints_ = 0, max_rows_ = 0;
  double height_ = 1.0;
  std::vector<Quat> rot_init_, rot_cur_, rot_trial_, global_;
  std::vector<Vec3> pos_;
  std::vector<int> col_of_joint_;
  std::vector<JointIndex> active_;
  std::vector<JointIndex> moving_;  // joints whose pose a step changes and the solve reads
  std::vector<char> moving_mark_;
  std::vector<int> live_rows_;     // residual rows that enter the step (active one-sided rows)
  std::vector<double> live_jac_;   // scratch of the step
  std::vector<FrameTerm> grouped_;       // the frame's terms, grouped by shared variables
  std::vector<int> group_end_, owner_, leader_;
  // The last grouping, reused while a frame's terms have the same joints and chain roots in
  // the same order on the same skeleton (consecutive frames of a clip mostly do): the
  // term index of each grouped_ entry, and what it was made for.
  std::vector<int> group_order_;
  std::vector<std::pair<JointIndex, JointIndex>> grouping_key_;
  const Skeleton* grouping_skeleton_ = nullptr;
  bool grouping_shared_root_ = false;
  std::vector<Mat3> a_inv_;      // (J_p^T J_p + mu I)^-1 per active joint
  std::vector<Mat3> prior_jac_;  // J_p per active joint
  Eigen::VectorXd e_, shift_, r_, g_, a_, step_, y_, prior_r_;
  Eigen::MatrixXd jac_, b_, s_;
};

// Solves one frame in place: `local_rotations` [J] and `root_translation` hold the
// transferred pose on input and the refined pose on output (only ancestors of constrained
// joints change; the root translation only with solve_root_translation).
// `local_translations`: empty or [J] (the motion's per-frame local translations).
// Rejects (Status): span sizes that do not match the skeleton, a workspace not sized for
// this skeleton and the terms' rows, a term joint out of range, options out of range
// (lambda < 0, max_iterations < 1, tolerance < 0).
Status solve_frame(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                   std::span<Quat> local_rotations, Vec3& root_translation,
                   std::span<const Vec3> local_translations, SolveWorkspace& workspace,
                   SolveReport& out_report);

// The same, starting the iterations from `start_rotations` ([J] local rotations, e.g. the
// previous frame's correction applied to this frame) when that pose has a lower objective
// than the input; the prior stays relative to the input `local_rotations`. Only the
// variables' entries of `start_rotations` are read. Frames whose input cost is 0 are
// still returned untouched.
Status solve_frame(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                   std::span<Quat> local_rotations, Vec3& root_translation,
                   std::span<const Vec3> local_translations, SolveWorkspace& workspace,
                   SolveReport& out_report, std::span<const Quat> start_rotations);

// Total residual rows of a term list.
int count_rows(std::span<const FrameTerm> terms);

// Residuals of `terms` at a posed frame (point: x - target; above: max(0, level - n.x)),
// unweighted, and J_e_delta with respect to L_k <- L_k * exp(delta_k) for every joint k
// (columns 3k .. 3k+2) and the root translation (last 3 columns). Sizes:
// out_residuals >= count_rows, out_jacobian >= count_rows x (3J + 3). For checks and
// benches; the solver uses the same code on its active columns.
void constraint_jacobian(const Skeleton& skeleton, std::span<const FrameTerm> terms,
                         std::span<const Quat> global_rotations, std::span<const Vec3> positions,
                         Eigen::Ref<Eigen::VectorXd> out_residuals, Eigen::Ref<Eigen::MatrixXd> out_jacobian);

// Hessian of u . x_joint (x_joint the world position of `joint` at a posed frame) with
// respect to the variables of constraint_jacobian: L_k <- L_k * exp(delta_k) for every
// joint k (rows/columns 3k .. 3k+2) and the root translation (last 3, always zero).
// With omega_{k,i} = G_k e_i and d_k = x - x_k:
//   m a strict ancestor of k:  d2x / d delta_{m,j} d delta_{k,i} = omega_{m,j} x (omega_{k,i} x d_k)
//   m == k:  the symmetric part 0.5 (omega_{k,j} x (omega_{k,i} x d_k) + (i <-> j))
// so block (m, k) is G_m^T [u]_x [d_k]_x G_k (symmetrised for m == k); joints that are not
// strict ancestors of `joint` have zero rows. This is the second-order term that the
// Gauss-Newton step drops (a point term's curvature is point_hessian with
// u = lambda weight (x - target); an active above row's with u = -lambda weight v n).
// Symmetric. Size: out_hessian >= (3J + 3) x (3J + 3); its top-left corner is overwritten.
// Sizes of the spans: J. For checks and for a Newton variant of the solver (issue 7).
void point_hessian(const Skeleton& skeleton, JointIndex joint, const Vec3& u,
                   std::span<const Quat> global_rotations, std::span<const Vec3> positions,
                   Eigen::Ref<Eigen::MatrixXd> out_hessian);

// The objective E of a frame (prior relative to `initial_rotations`, lambda and weights
// from `options`/terms, no multiplier shift, no root translation prior unless
// solve_root_translation). For tests comparing methods.
double frame_objective(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                       std::span<const Quat> initial_rotations, const Vec3& initial_root,
                       std::span<const Quat> local_rotations, const Vec3& root_translation,
                       std::span<const Vec3> local_translations);

}  // namespace motionmill
