// GCC 12 reports a false -Wmaybe-uninitialized inside its own AVX-512 intrinsics
// (`__Y = __Y` in avx512fintrin.h, GCC PR 105593) when Eigen vectorises reductions over
// dynamic vectors with -march=native. The warning is about the compiler's header, not this code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "engine/solver/solve_frame.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#if defined(__AVX__)
#include <immintrin.h>
#endif

#include "engine/kinematics/fk.h"
#include "engine/math/so3.h"
#include "engine/skeleton/measure.h"
#include "engine/solver/limb_start.h"

namespace motionmill {

namespace {
constexpr double kSqrt2 = std::numbers::sqrt2;
}  // namespace

SolveWorkspace::SolveWorkspace(const Skeleton& skeleton, int max_rows)
    : num_joints_(skeleton.num_joints()), max_rows_(std::max(0, max_rows)) {
  const auto j = static_cast<size_t>(num_joints_);
  height_ = std::max(skeleton_size(skeleton), 1e-12);
  rot_init_.resize(j);
  rot_cur_.resize(j);
  rot_trial_.resize(j);
  global_.resize(j);
  pos_.resize(j);
  col_of_joint_.resize(j);
  active_.reserve(j);
  moving_.reserve(j);
  moving_mark_.resize(j);
  live_rows_.resize(static_cast<size_t>(max_rows_));
  live_jac_.resize(3 * static_cast<size_t>(max_rows_));
  owner_.resize(j);
  grouped_.reserve(static_cast<size_t>(max_rows_));
  group_end_.reserve(static_cast<size_t>(max_rows_));
  leader_.reserve(static_cast<size_t>(max_rows_));
  a_inv_.resize(j);
  prior_jac_.resize(j);
  const Eigen::Index n = 3 * num_joints_ + 3, m = max_rows_;
  e_.setZero(m);
  shift_.setZero(m);
  r_.setZero(m);
  y_.setZero(m);
  g_.setZero(n);
  a_.setZero(n);
  step_.setZero(n);
  prior_r_.setZero(n);
  jac_.setZero(m, n);
  b_.setZero(n, m);
  s_.setZero(m, m);
}

int count_rows(std::span<const FrameTerm> terms) {
  int rows = 0;
  for (const FrameTerm& t : terms) rows += term_rows(t);
  return rows;
}

namespace {

// Raw residual rows (point: x - target; above: g = level - n.x, NOT clipped) and, when
// `jac` is given, their Jacobian on the columns `col_of_joint` (-1 = not a variable) and
// `translation_col` (-1 = none). The Jacobian of an above row is that of g.
// `lambda` >= 0 scales each term's Jacobian rows by sqrt(lambda * weight) (the solver's
// weighted rows); < 0 leaves them unweighted.
template <class JacobianRef>
void fill_rows(const Skeleton& s, std::span<const FrameTerm> terms, std::span<const Quat> global,
               std::span<const Vec3> pos, const int* col_of_joint, int translation_col, double* e_raw,
               JacobianRef* jac, double lambda = -1) {
  int row = 0;
  for (const FrameTerm& t : terms) {
    const Vec3& x = pos[static_cast<size_t>(t.joint)];
    const bool point = t.kind == TermKind::kPoint;
    if (point) {
      const Vec3 e = x - t.target;
      e_raw[row] = e.x();
      e_raw[row + 1] = e.y();
      e_raw[row + 2] = e.z();
    } else {
      e_raw[row] = t.level - t.normal.dot(x);
    }
    if (jac != nullptr) {  // only the structural non-zeros: the caller zeroes the rest once
      const double sw = lambda >= 0 ? std::sqrt(lambda * t.weight) : 1.0;
      for (JointIndex k = s.parent(t.joint); k != kNoParent; k = s.parent(k)) {
        const int col = col_of_joint[k];
        if (col < 0) continue;
        // -[x - x_k]_x G_k, column by column: G_k e_i x (x - x_k).
        const Mat3 rot = global[static_cast<size_t>(k)].toRotationMatrix();
        const Vec3 d = sw * (x - pos[static_cast<size_t>(k)]);
        Mat3 block;
        block.col(0) = rot.col(0).cross(d);
        block.col(1) = rot.col(1).cross(d);
        block.col(2) = rot.col(2).cross(d);
        if (point) {
          jac->template block<3, 3>(row, col) = block;
        } else {
          jac->template block<1, 3>(row, col) = -t.normal.transpose() * block;
        }
      }
      if (translation_col >= 0) {
        if (point) {
          jac->template block<3, 3>(row, translation_col) = sw * Mat3::Identity();
        } else {
          jac->template block<1, 3>(row, translation_col) = -sw * t.normal.transpose();
        }
      }
    }
    row += point ? 3 : 1;
  }
}

// Adds Hess(u . x_joint) on the columns `col_of_joint` (-1 = not a variable); see
// point_hessian in the header for the blocks. `chain` and `chain_c` are scratch of J entries.
template <class HessianRef>
void add_point_hessian(const Skeleton& s, JointIndex joint, const Vec3& u, const Mat3* rotm,
                       std::span<const Vec3> pos, const int* col_of_joint, int* chain, Mat3* chain_c,
                       HessianRef& h) {
  const Vec3& x = pos[static_cast<size_t>(joint)];
  const Mat3 su = skew(u);
  int n = 0;
  for (JointIndex k = s.parent(joint); k != kNoParent; k = s.parent(k)) {
    if (col_of_joint[k] < 0) continue;
    chain[n] = k;
    chain_c[n] = su * skew(x - pos[static_cast<size_t>(k)]) * rotm[k];
    ++n;
  }
  // chain runs from the joint's parent upwards: chain[b] is a strict ancestor of chain[a] for b > a.
  for (int a = 0; a < n; ++a) {
    const int ck = col_of_joint[chain[a]];
    const Mat3 own = rotm[chain[a]].transpose() * chain_c[a];
    h.template block<3, 3>(ck, ck) += 0.5 * (own + own.transpose());
    for (int b = a + 1; b < n; ++b) {
      const int cm = col_of_joint[chain[b]];
      const Mat3 cross = rotm[chain[b]].transpose() * chain_c[a];
      h.template block<3, 3>(cm, ck) += cross;
      h.template block<3, 3>(ck, cm) += cross.transpose();
    }
  }
}

// dst = q by one 32-byte store. The next joint reads its parent's rotation back at once,
// also as 16 bytes at offset 8 (GCC pairs y and z), which a copy in 16-byte halves cannot
// forward: the load waits for the stores to reach the cache. Eigen's product alone made
// that a third of this function's time; with its result stored whole (engine/core/detail/
// quat_product_avx.h) the plain assignment still measured 5% slower in BM_RefineClipFeet.
inline void store_whole(const Quat& q, Quat& dst) {
#if defined(__AVX__)
  const double* c = q.coeffs().data();
  _mm256_storeu_pd(dst.coeffs().data(), _mm256_set_m128d(_mm_loadu_pd(c + 2), _mm_loadu_pd(c)));
#else
  dst = q;
#endif
}

// Forward kinematics of `joints` only (index order, so parents first; each joint's parent
// either listed or already posed), with the root translation `t` and per-frame local
// translations `local_t` (or the offsets when empty).
void pose_joints(const Skeleton& s, std::span<const JointIndex> joints, std::span<const Quat> rot, const Vec3& t,
                 std::span<const Vec3> local_t, std::span<Quat> global, std::span<Vec3> pos) {
  const bool has_t = !local_t.empty();
  for (JointIndex j : joints) {
    const auto ju = static_cast<size_t>(j);
    if (j == 0) {
      global[0] = rot[0];
      pos[0] = t;
      continue;
    }
    const auto p = static_cast<size_t>(s.parent(j));
    pos[ju] = pos[p] + global[p] * (has_t ? local_t[ju] : s.offset(j));
    store_whole(global[p] * rot[ju], global[ju]);
  }
}

}  // namespace

void point_hessian(const Skeleton& skeleton, JointIndex joint, const Vec3& u,
                   std::span<const Quat> global_rotations, std::span<const Vec3> positions,
                   Eigen::Ref<Eigen::MatrixXd> out_hessian) {
  const auto nj = static_cast<size_t>(skeleton.num_joints());
  std::vector<int> cols(nj);
  std::vector<Mat3> rotm(nj);
  for (size_t k = 0; k < nj; ++k) {
    cols[k] = 3 * static_cast<int>(k);
    rotm[k] = global_rotations[k].toRotationMatrix();
  }
  std::vector<int> chain(nj);
  std::vector<Mat3> chain_c(nj);
  const auto n = static_cast<Eigen::Index>(3 * nj + 3);
  auto h = out_hessian.topLeftCorner(n, n);
  h.setZero();
  add_point_hessian(skeleton, joint, u, rotm.data(), positions, cols.data(), chain.data(), chain_c.data(), h);
}

void constraint_jacobian(const Skeleton& skeleton, std::span<const FrameTerm> terms,
                         std::span<const Quat> global_rotations, std::span<const Vec3> positions,
                         Eigen::Ref<Eigen::VectorXd> out_residuals, Eigen::Ref<Eigen::MatrixXd> out_jacobian) {
  const int nj = skeleton.num_joints();
  std::vector<int> cols(static_cast<size_t>(nj));
  for (int k = 0; k < nj; ++k) cols[static_cast<size_t>(k)] = 3 * k;
  const int rows = count_rows(terms);
  auto jac = out_jacobian.topLeftCorner(rows, 3 * nj + 3);
  jac.setZero();
  fill_rows(skeleton, terms, global_rotations, positions, cols.data(), 3 * nj, out_residuals.data(), &jac);
  int row = 0;
  for (const FrameTerm& t : terms) {
    if (t.kind == TermKind::kAbove && out_residuals[row] <= 0) {
      out_residuals[row] = 0;
      jac.row(row).setZero();
    }
    row += term_rows(t);
  }
}

// The solver proper. A struct with access to the workspace's buffers.
struct SolveFrameAccess {
  static void solve_group(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                          std::span<Quat> local_rotations, Vec3& root_translation,
                          std::span<const Vec3> local_translations, SolveWorkspace& ws, SolveReport& out_report,
                          std::span<const Quat> start_rotations);
  static void group_terms(const Skeleton& s, std::span<const FrameTerm> terms, bool shared_root,
                          SolveWorkspace& ws);

  const Skeleton& s;
  std::span<const FrameTerm> terms;
  const SolverOptions& opt;
  std::span<const Vec3> local_t;
  SolveWorkspace& ws;
  int rows = 0;
  int live_rows = 0;  // rows with a non-zero Jacobian at the last linearize (ws.live_rows_)
  int num_vars = 0;  // columns
  int translation_col = -1;
  double translation_weight = 0;
  Vec3 t_init = Vec3::Zero(), t_cur = Vec3::Zero(), t_trial = Vec3::Zero();

  // Forward kinematics of the joints the iterations read (ws.moving_: the variables and
  // the constrained joints, parents first); every other joint is fixed during a solve.
  void fk(std::span<const Quat> rot, const Vec3& t) {
    pose_joints(s, ws.moving_, rot, t, local_t, ws.global_, ws.pos_);
  }

  // Cost at the pose last passed to fk(), with rotations `rot` and root `t`, including
  // the multiplier shift. Fills ws.e_ with raw rows.
  double cost_at(std::span<const Quat> rot, const Vec3& t, bool shifted) {
    double prior = 0;
    for (JointIndex k : ws.active_) {
      const Quat d = ws.rot_init_[static_cast<size_t>(k)].conjugate() * rot[static_cast<size_t>(k)];
      prior += 8.0 * d.vec().squaredNorm() / d.squaredNorm();
    }
    if (translation_col >= 0) prior += translation_weight * (t - t_init).squaredNorm();
    fill_rows<Eigen::Block<Eigen::MatrixXd>>(s, terms, ws.global_, ws.pos_, ws.col_of_joint_.data(), -1,
                                             ws.e_.data(), nullptr);
    double c = 0;
    int row = 0;
    for (const FrameTerm& term : terms) {
      const double w = opt.lambda * term.weight;
      if (term.kind == TermKind::kPoint) {
        for (int i = 0; i < 3; ++i) {
          const double v = ws.e_[row + i] + (shifted ? ws.shift_[row + i] : 0.0);
          c += w * v * v;
        }
        row += 3;
      } else {
        const double v = std::max(0.0, ws.e_[row] + (shifted ? ws.shift_[row] : 0.0));
        c += w * v * v;
        row += 1;
      }
    }
    return prior + c;
  }

  // Whether a one-sided row is violated at the pose last passed to cost_at().
  bool one_sided_active() const {
    int row = 0;
    for (const FrameTerm& term : terms) {
      if (term.kind == TermKind::kAbove && ws.e_[row] > 0) return true;
      row += term_rows(term);
    }
    return false;
  }

  double max_residual() const {
    double worst = 0;
    int row = 0;
    for (const FrameTerm& term : terms) {
      if (term.kind == TermKind::kPoint) {
        worst = std::max(worst, ws.e_.segment<3>(row).norm());
        row += 3;
      } else {
        worst = std::max(worst, std::max(0.0, ws.e_[row]));
        row += 1;
      }
    }
    return worst;
  }

  // Linearises at the current pose (fk of rot_cur_ done): weighted residual r, weighted
  // Jacobian J' (rows x num_vars), prior residual and blocks, gradient g = J^T r (half
  // the gradient of E).
  void linearize() {
    live_rows = 0;
    auto jac = ws.jac_.topLeftCorner(rows, num_vars);
    fill_rows(s, terms, ws.global_, ws.pos_, ws.col_of_joint_.data(), translation_col, ws.e_.data(), &jac,
              opt.lambda);
    int row = 0;
    for (const FrameTerm& term : terms) {
      const double sw = std::sqrt(opt.lambda * term.weight);
      const int n = term_rows(term);
      for (int i = 0; i < n; ++i) {
        double v = ws.e_[row + i] + ws.shift_[row + i];
        if (term.kind == TermKind::kAbove && v <= 0) {
          v = 0;
          jac.row(row + i).setZero();
        } else {
          ws.live_rows_[static_cast<size_t>(live_rows++)] = row + i;
        }
        ws.r_[row + i] = sw * v;
      }
      row += n;
    }
    auto g = ws.g_.head(num_vars);
    const int* live = ws.live_rows_.data();
    for (int c = 0; c < num_vars; ++c) {
      const double* jc = ws.jac_.data() + c * ws.jac_.outerStride();
      double v = 0;
      for (int i = 0; i < live_rows; ++i) v += jc[live[i]] * ws.r_[live[i]];
      g[c] = v;
    }
    for (size_t a = 0; a < ws.active_.size(); ++a) {
      const auto k = static_cast<size_t>(ws.active_[a]);
      Quat d = ws.rot_init_[k].conjugate() * ws.rot_cur_[k];
      d.normalize();
      d = canonical(d);
      const Vec3 rp = 2.0 * kSqrt2 * d.vec();
      const Mat3 jp = kSqrt2 * (d.w() * Mat3::Identity() + skew(d.vec()));
      ws.prior_jac_[a] = jp;
      g.segment<3>(static_cast<Eigen::Index>(3 * a)) += jp.transpose() * rp;
    }
    if (translation_col >= 0) g.segment<3>(translation_col) += translation_weight * (t_cur - t_init);
  }

  // The damped Gauss-Newton step in constraint space (Woodbury):
  //   (A + J'^T J') step = -g,  A = blockdiag(J_p^T J_p + mu I):
  //   step = -(A^-1 g - B S^-1 J' A^-1 g),  B = A^-1 J'^T,  S = I + J' B (m x m, SPD, >= I).
  // Plain loops over the 3-column blocks: the sizes are tiny and known only at run time,
  // where Eigen's coefficient-wise products cost more than the arithmetic.
  void lm_step(double mu) {
    // Rows of inactive one-sided terms are zero: only the live rows enter S (m x m).
    const int m = live_rows;
    const int* live = ws.live_rows_.data();
    const double* jac = ws.jac_.data();  // column c at jac + c * ldj
    const Eigen::Index ldj = ws.jac_.outerStride();
    double* b = ws.b_.data();  // B(c, i) at b[c + i * ldb], i a live row's position
    const Eigen::Index ldb = ws.b_.outerStride();
    double* sm = ws.s_.data();  // S(i, k) at sm[i + k * lds], lower triangle
    const Eigen::Index lds = ws.s_.outerStride();
    double* a = ws.a_.data();
    const double* g = ws.g_.data();
    double* jl = ws.live_jac_.data();  // the live rows of one 3-column block, [3 x m]
    for (int k = 0; k < m; ++k) {
      for (int i = k; i < m; ++i) sm[i + k * lds] = i == k ? 1.0 : 0.0;
    }
    // One 3-column block: B_c = M J_c^T, S += J_c B_c (M = A_c^-1, symmetric).
    auto add_block = [&](int c, const Mat3& inv) {
      const double* j0 = jac + c * ldj;
      const double* j1 = j0 + ldj;
      const double* j2 = j1 + ldj;
      for (int i = 0; i < m; ++i) {
        const int r = live[i];
        const Vec3 jr(j0[r], j1[r], j2[r]);
        jl[3 * i] = jr.x();
        jl[3 * i + 1] = jr.y();
        jl[3 * i + 2] = jr.z();
        const Vec3 br = inv * jr;
        double* bc = b + c + i * ldb;
        bc[0] = br.x();
        bc[1] = br.y();
        bc[2] = br.z();
      }
      for (int k = 0; k < m; ++k) {
        const double* bk = b + c + k * ldb;
        double* sk = sm + k * lds;
        for (int i = k; i < m; ++i) sk[i] += jl[3 * i] * bk[0] + jl[3 * i + 1] * bk[1] + jl[3 * i + 2] * bk[2];
      }
      const Vec3 ac = inv * Vec3(g[c], g[c + 1], g[c + 2]);
      a[c] = ac.x();
      a[c + 1] = ac.y();
      a[c + 2] = ac.z();
    };
    for (size_t i = 0; i < ws.active_.size(); ++i) {
      const Mat3& jp = ws.prior_jac_[i];
      ws.a_inv_[i] = (jp.transpose() * jp + mu * Mat3::Identity()).inverse();
      add_block(static_cast<int>(3 * i), ws.a_inv_[i]);
    }
    if (translation_col >= 0) add_block(translation_col, Mat3::Identity() / (translation_weight + mu));
    double* y = ws.y_.data();
    for (int i = 0; i < m; ++i) y[i] = 0;
    for (int c = 0; c < num_vars; ++c) {
      const double* jc = jac + c * ldj;
      const double ac = a[c];
      for (int i = 0; i < m; ++i) y[i] += jc[live[i]] * ac;
    }
    auto s_block = ws.s_.topLeftCorner(m, m);
    auto y_block = ws.y_.head(m);
    cholesky_solve_in_place(s_block, y_block);
    double* step = ws.step_.data();
    for (int c = 0; c < num_vars; ++c) {
      double by = 0;
      for (int i = 0; i < m; ++i) by += b[c + i * ldb] * y[i];
      step[c] = by - a[c];
    }
  }

  // In-place Cholesky of an SPD matrix (lower triangle) and solve; S >= I here, so no pivoting.
  template <class M, class V>
  static void cholesky_solve_in_place(M& m, V& v) {
    const Eigen::Index n = m.rows();
    for (Eigen::Index j = 0; j < n; ++j) {
      double d = m(j, j);
      for (Eigen::Index k = 0; k < j; ++k) d -= m(j, k) * m(j, k);
      d = std::sqrt(std::max(d, 1e-300));
      m(j, j) = d;
      for (Eigen::Index i = j + 1; i < n; ++i) {
        double x = m(i, j);
        for (Eigen::Index k = 0; k < j; ++k) x -= m(i, k) * m(j, k);
        m(i, j) = x / d;
      }
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      double x = v[i];
      for (Eigen::Index k = 0; k < i; ++k) x -= m(i, k) * v[k];
      v[i] = x / m(i, i);
    }
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      double x = v[i];
      for (Eigen::Index k = i + 1; k < n; ++k) x -= m(k, i) * v[k];
      v[i] = x / m(i, i);
    }
  }

  // rot_trial = rot_cur (+) scale * step; t_trial likewise.
  // Only the variables' entries differ between rot_cur_ and rot_trial_ (both start as the
  // input and only variables are written), so only those are rebuilt.
  void make_trial(double scale) {
    for (size_t i = 0; i < ws.active_.size(); ++i) {
      const auto k = static_cast<size_t>(ws.active_[i]);
      Quat q = ws.rot_cur_[k] * so3_exp(scale * ws.step_.segment<3>(static_cast<Eigen::Index>(3 * i)));
      q.normalize();
      ws.rot_trial_[k] = q;
    }
    t_trial = t_cur;
    if (translation_col >= 0) t_trial += scale * ws.step_.segment<3>(translation_col);
  }

  double eval_trial() {
    fk(ws.rot_trial_, t_trial);
    return cost_at(ws.rot_trial_, t_trial, true);
  }

  void accept_trial() {
    std::swap(ws.rot_cur_, ws.rot_trial_);
    t_cur = t_trial;
  }

  // One inner solve with the current shift. Returns iterations; sets converged.
  // Relative cost decrease that ends an inner solve. Hard mode needs accurate inner
  // minima, or the multiplier updates stall short of a zero residual.
  double inner_tolerance() const {
    return opt.mode == SolverOptions::Mode::kHard ? std::min(opt.tolerance, 1e-13) : opt.tolerance;
  }

  int inner_lm(double& cost, bool& converged) {
    double mu = 1e-3, nu = 2.0;
    int it = 0;
    converged = false;
    while (it < opt.max_iterations) {
      fk(ws.rot_cur_, t_cur);
      linearize();
      ++it;
      bool accepted = false;
      double new_cost = cost;
      for (int retry = 0; retry < 30; ++retry) {
        lm_step(mu);
        make_trial(1.0);
        new_cost = eval_trial();
        if (std::isfinite(new_cost) && new_cost < cost) {
          accepted = true;
          // Nielsen's update: the gain ratio rho = actual / predicted decrease sets the
          // damping (predicted: E - |r + J s|^2 = -g.s + mu |s|^2 for the damped step).
          const auto step = ws.step_.head(num_vars);
          const double predicted = -ws.g_.head(num_vars).dot(step) + mu * step.squaredNorm();
          const double rho = predicted > 0 ? (cost - new_cost) / predicted : 1.0;
          const double t = 2.0 * rho - 1.0;
          mu = std::max(mu * std::max(1.0 / 3.0, 1.0 - t * t * t), 1e-12);
          nu = 2.0;
          break;
        }
        mu *= nu;
        nu *= 2.0;
      }
      if (!accepted) {  // no descent left at this precision: a minimum
        converged = true;
        break;
      }
      const double decrease = cost - new_cost;
      const double step_norm = ws.step_.head(num_vars).lpNorm<Eigen::Infinity>();
      accept_trial();
      cost = new_cost;
      if (decrease <= inner_tolerance() * cost || step_norm < 1e-13) {
        converged = true;
        break;
      }
    }
    return it;
  }

  int inner_gd(double& cost, bool& converged, double& alpha) {
    int it = 0;
    converged = false;
    while (it < opt.max_iterations) {
      fk(ws.rot_cur_, t_cur);
      linearize();
      ++it;
      auto g = ws.g_.head(num_vars);
      const double g2 = g.squaredNorm();  // E'(x) = 2 g
      if (g2 == 0) {
        converged = true;
        break;
      }
      ws.step_.head(num_vars) = -2.0 * g;
      bool accepted = false;
      double new_cost = cost;
      for (int halving = 0; halving < 60; ++halving) {
        make_trial(alpha);
        new_cost = eval_trial();
        if (std::isfinite(new_cost) && new_cost <= cost - 1e-4 * alpha * 4.0 * g2) {
          accepted = true;
          break;
        }
        alpha *= 0.5;
      }
      if (!accepted) {
        converged = true;
        break;
      }
      const double decrease = cost - new_cost;
      accept_trial();
      cost = new_cost;
      alpha *= 2.0;
      if (decrease <= inner_tolerance() * cost) {
        converged = true;
        break;
      }
    }
    return it;
  }
};

namespace {
Status check_solve_args(const Skeleton& s, std::span<const FrameTerm> terms, const SolverOptions& opt,
                        std::span<Quat> rot, std::span<const Vec3> local_t, const SolveWorkspace& ws) {
  const int nj = s.num_joints();
  if (static_cast<int>(rot.size()) != nj)
    return error(ErrorCode::kInvalidArgument, "solve_frame: local_rotations: size " + std::to_string(rot.size()) +
                                                  ", need " + std::to_string(nj) + " (joints)");
  if (!local_t.empty() && static_cast<int>(local_t.size()) != nj)
    return error(ErrorCode::kInvalidArgument, "solve_frame: local_translations: size " +
                                                  std::to_string(local_t.size()) + ", need 0 or " +
                                                  std::to_string(nj) + " (joints)");
  const int rows = count_rows(terms);
  if (!ws.fits(nj, rows))
    return error(ErrorCode::kInvalidArgument,
                 "solve_frame: workspace sized for " + std::to_string(ws.num_joints()) + " joints and " +
                     std::to_string(ws.max_rows()) + " rows, need " + std::to_string(nj) + " and " +
                     std::to_string(rows));
  for (const FrameTerm& t : terms) {
    if (t.joint < 0 || t.joint >= nj)
      return error(ErrorCode::kInvalidArgument, "solve_frame: term joint " + std::to_string(t.joint) +
                                                    " outside the skeleton's " + std::to_string(nj) + " joints");
    if (t.chain_root < kNoParent || t.chain_root >= nj)
      return error(ErrorCode::kInvalidArgument, "solve_frame: term chain_root " + std::to_string(t.chain_root) +
                                                    " outside the skeleton's " + std::to_string(nj) + " joints");
    if (!(t.weight >= 0) || !std::isfinite(t.weight))
      return error(ErrorCode::kInvalidArgument, "solve_frame: term weight must be finite and >= 0");
  }
  if (!(opt.lambda >= 0) || !std::isfinite(opt.lambda))
    return error(ErrorCode::kInvalidArgument, "solver.lambda must be finite and >= 0");
  if (opt.max_iterations < 1)
    return error(ErrorCode::kInvalidArgument, "solver.max_iterations must be >= 1, got " +
                                                  std::to_string(opt.max_iterations));
  if (!(opt.tolerance >= 0))
    return error(ErrorCode::kInvalidArgument, "solver.tolerance must be >= 0");
  return {};
}
}  // namespace

Status solve_frame(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                   std::span<Quat> local_rotations, Vec3& root_translation,
                   std::span<const Vec3> local_translations, SolveWorkspace& ws, SolveReport& out_report) {
  return solve_frame(skeleton, terms, options, local_rotations, root_translation, local_translations, ws, out_report,
                     {});
}

// Solves one group of terms that shares no variable with the others (checked arguments).
void SolveFrameAccess::solve_group(const Skeleton& skeleton, std::span<const FrameTerm> terms,
                                   const SolverOptions& options, std::span<Quat> local_rotations,
                                   Vec3& root_translation, std::span<const Vec3> local_translations,
                                   SolveWorkspace& ws, SolveReport& out_report,
                                   std::span<const Quat> start_rotations) {
  out_report = SolveReport{};
  out_report.converged = true;
  SolveFrameAccess p{skeleton, terms, options, local_translations, ws};
  p.rows = count_rows(terms);
  const int nj = skeleton.num_joints();
  // Variables: strict ancestors of constrained joints, in index order.
  std::fill(ws.col_of_joint_.begin(), ws.col_of_joint_.end(), 0);
  for (const FrameTerm& t : terms) {
    for (JointIndex k = skeleton.parent(t.joint); k != kNoParent; k = skeleton.parent(k)) {
      ws.col_of_joint_[static_cast<size_t>(k)] = 1;
      if (k == t.chain_root) break;
    }
  }
  // Joints whose pose the iterations change and read: the variables and the constrained
  // joints (the whole path to the root when the root translation is a variable).
  std::vector<char>& moving = ws.moving_mark_;
  std::fill(moving.begin(), moving.end(), 0);
  for (const FrameTerm& t : terms) {
    for (JointIndex k = t.joint; k != kNoParent; k = skeleton.parent(k)) {
      moving[static_cast<size_t>(k)] = 1;
      if (k == t.chain_root && !options.solve_root_translation) break;
    }
  }
  ws.active_.clear();
  ws.moving_.clear();
  for (JointIndex k = 0; k < nj; ++k) {
    if (ws.col_of_joint_[static_cast<size_t>(k)] != 0) {
      ws.col_of_joint_[static_cast<size_t>(k)] = 3 * static_cast<int>(ws.active_.size());
      ws.active_.push_back(k);
    } else {
      ws.col_of_joint_[static_cast<size_t>(k)] = -1;
    }
    if (moving[static_cast<size_t>(k)] != 0) ws.moving_.push_back(k);
  }
  p.num_vars = 3 * static_cast<int>(ws.active_.size());
  if (options.solve_root_translation) {
    p.translation_col = p.num_vars;
    p.num_vars += 3;
    p.translation_weight = options.root_translation_weight / (ws.height_ * ws.height_);
  }
  // The iterations read and write the rotations of the moving joints only (the FK over
  // ws.moving_, the prior and the steps over the variables, a subset): the other entries
  // are not copied (three copies of every joint: 2% of a contacts job's solve). Builds
  // with assertions poison them, so that a read of one shows up as NaN in the tests.
#ifndef NDEBUG
  const Quat poison(NAN, NAN, NAN, NAN);
  std::fill(ws.rot_init_.begin(), ws.rot_init_.end(), poison);
  std::fill(ws.rot_cur_.begin(), ws.rot_cur_.end(), poison);
  std::fill(ws.rot_trial_.begin(), ws.rot_trial_.end(), poison);
#endif
  for (const JointIndex k : ws.moving_) {
    const auto ku = static_cast<size_t>(k);
    ws.rot_init_[ku] = ws.rot_cur_[ku] = ws.rot_trial_[ku] = local_rotations[ku];
  }
  p.t_init = p.t_cur = root_translation;
  ws.shift_.head(p.rows).setZero();
  ws.jac_.topLeftCorner(p.rows, p.num_vars).setZero();  // fill_rows writes the same blocks every step

  // ws.global_ / ws.pos_ hold the FK of local_rotations on the terms' paths to the root
  // (solve_frame poses them once per frame; every group leaves them so: its last FK is of
  // its result, and no other group reads the joints it moves).
  double cost = p.cost_at(ws.rot_cur_, p.t_cur, false);
  out_report.initial_cost = cost;
  out_report.final_cost = cost;
  out_report.max_residual = p.max_residual();
  if (!std::isfinite(cost)) {
    out_report.converged = false;
    return;  // reported, input untouched
  }
  if (cost == 0 || p.num_vars == 0) return;
  // Whether ws.global_ / ws.pos_ hold the FK of rot_cur_ (an evaluated trial that is
  // rejected leaves them at the trial), so no FK is redone on a pose already posed.
  bool posed_current = true;
  if (!start_rotations.empty()) {  // a warm start, taken only where it is better
    for (JointIndex k : ws.active_) ws.rot_trial_[static_cast<size_t>(k)] = start_rotations[static_cast<size_t>(k)];
    p.t_trial = p.t_cur;
    const double start_cost = p.eval_trial();
    posed_current = false;
    if (std::isfinite(start_cost) && start_cost < cost) {
      p.accept_trial();
      posed_current = true;
      cost = start_cost;
    }
  }
  // A planted leg starts from its reduced minimum (limb_start.h). When no floor is in the
  // way, that is the answer: hard mode, the constrained minimum (when it meets every
  // target); soft mode, the penalty minimum (to first order in 1 / (lambda weight)).
  const bool hard = options.mode == SolverOptions::Mode::kHard;
  int limb_iterations = 0;
  bool limb_solved = false;
  // Levenberg-Marquardt only: gradient descent stays the seed's method, the baseline.
  if (options.limb_start && options.method == SolverOptions::Method::kLevenbergMarquardt &&
      !options.solve_root_translation) {
    if (const std::optional<TwoBoneLimb> limb = find_two_bone_limb(skeleton, terms, ws.active_)) {
      // First with the knee towards the toes (limb_start.h, 2b); where that is not the
      // answer (a floor in the way, or no better than the start), the plain limb minimum,
      // from which the full solve does not creep back along the swivel.
      for (const bool towards_toes : {options.knee_towards_toes, false}) {
        if (!posed_current) p.fk(ws.rot_cur_, p.t_cur);
        posed_current = true;
        for (JointIndex k : ws.active_) ws.rot_trial_[static_cast<size_t>(k)] = ws.rot_cur_[static_cast<size_t>(k)];
        bool turned = false;
        int iterations = 0;
        const bool found = limb_minimum(skeleton, *limb, terms, hard ? -1.0 : options.lambda, ws.rot_init_,
                                        ws.global_, ws.pos_, ws.rot_trial_, iterations, towards_toes, &turned);
        limb_iterations += iterations;
        if (!found) break;
        p.t_trial = p.t_cur;
        const double limb_cost = p.eval_trial();  // the shift is still 0: the unshifted cost
        posed_current = false;
        const bool better = std::isfinite(limb_cost) && limb_cost < cost;
        const bool solved =
            better && (hard ? p.max_residual() <= options.residual_tolerance : !p.one_sided_active());
        if (better && (solved || !turned)) {
          limb_solved = solved;
          p.accept_trial();
          posed_current = true;
          cost = limb_cost;
        }
        if (limb_solved || !turned) break;  // (not turned: the second try is the same)
      }
    }
  }

  const int outer_max = limb_solved ? 0 : hard ? std::max(1, options.max_outer_iterations) : 1;
  double alpha = 1.0 / (1.0 + options.lambda);
  bool converged = limb_solved;
  int iterations = 0;
  for (int outer = 0; outer < outer_max; ++outer) {
    bool inner_converged = false;
    iterations += options.method == SolverOptions::Method::kLevenbergMarquardt
                      ? p.inner_lm(cost, inner_converged)
                      : p.inner_gd(cost, inner_converged, alpha);
    p.fk(ws.rot_cur_, p.t_cur);
    posed_current = true;
    p.cost_at(ws.rot_cur_, p.t_cur, false);  // refreshes e_ with the true residuals
    const double worst = p.max_residual();
    if (!hard) {
      converged = inner_converged;
      break;
    }
    if (worst <= options.residual_tolerance) {
      converged = true;
      break;
    }
    // Multiplier update (shift = multiplier / (lambda weight)): equality rows accumulate
    // the residual, one-sided rows are clipped at 0.
    int row = 0;
    for (const FrameTerm& t : terms) {
      if (t.kind == TermKind::kPoint) {
        ws.shift_.segment<3>(row) += ws.e_.segment<3>(row);
        row += 3;
      } else {
        ws.shift_[row] = std::max(0.0, ws.shift_[row] + ws.e_[row]);
        row += 1;
      }
    }
    cost = p.cost_at(ws.rot_cur_, p.t_cur, true);
  }
  // A straight leg's knee towards the toes (limb_start.h, 2b), where the limb did not
  // settle the group: the full solve stops at a sideways minimum, either side.
  if (!limb_solved && options.knee_towards_toes && options.method == SolverOptions::Method::kLevenbergMarquardt &&
      !options.solve_root_translation) {
    if (!posed_current) p.fk(ws.rot_cur_, p.t_cur);
    posed_current = !turn_knees_towards_toes(skeleton, terms, ws.active_, ws.rot_init_, ws.global_, ws.pos_,
                                             ws.rot_cur_);
  }
  // The loop ends on the FK of its result, and a solved limb on its accepted trial (whose
  // cost and residuals, with no shift yet, are the final ones).
  if (!posed_current) p.fk(ws.rot_cur_, p.t_cur);
  const double final_cost = limb_solved ? cost : p.cost_at(ws.rot_cur_, p.t_cur, false);
  out_report.iterations = iterations + limb_iterations;
  out_report.converged = converged;
  out_report.final_cost = final_cost;
  out_report.max_residual = p.max_residual();
  for (JointIndex k : ws.active_) local_rotations[static_cast<size_t>(k)] = ws.rot_cur_[static_cast<size_t>(k)];
  if (options.solve_root_translation) root_translation = p.t_cur;
}

// Term groups that share no variable and where no term hangs below another group's
// variable (union-find over the joints each term may rotate and the joints above it):
// the objective is a sum over groups, so each is its own smaller problem with its own
// convergence (one foot's plant does not keep iterating because the other creeps).
// Writes the terms grouped into ws.grouped_ and each group's end into ws.group_end_. The
// grouping depends only on each term's joint and chain root (and the skeleton): when those
// are the previous frame's, its order is reused (the union-find on every frame was 5% of
// a contacts job's solve).
void SolveFrameAccess::group_terms(const Skeleton& s, std::span<const FrameTerm> terms, bool shared_root,
                                   SolveWorkspace& ws) {
  const int n = static_cast<int>(terms.size());
  std::vector<std::pair<JointIndex, JointIndex>>& key = ws.grouping_key_;
  bool same = ws.grouping_skeleton_ == &s && ws.grouping_shared_root_ == shared_root && key.size() == terms.size();
  for (size_t i = 0; same && i < terms.size(); ++i) same = key[i] == std::pair(terms[i].joint, terms[i].chain_root);
  if (!same) {
    std::vector<int>& leader = ws.leader_;
    std::vector<int>& owner = ws.owner_;
    leader.resize(static_cast<size_t>(n));
    auto find = [&](int i) {  // with path halving
      while (leader[static_cast<size_t>(i)] != i) {
        int& up = leader[static_cast<size_t>(i)];
        up = leader[static_cast<size_t>(up)];
        i = up;
      }
      return i;
    };
    auto unite = [&](int i, int j) {
      const int a = find(i), b = find(j);
      leader[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
    };
    std::fill(owner.begin(), owner.end(), -1);
    for (int i = 0; i < n; ++i) {  // terms that may turn the same joint
      leader[static_cast<size_t>(i)] = shared_root ? 0 : i;  // the root translation joins every term
      const FrameTerm& t = terms[static_cast<size_t>(i)];
      for (JointIndex k = s.parent(t.joint); k != kNoParent; k = s.parent(k)) {
        int& o = owner[static_cast<size_t>(k)];
        if (o < 0) {
          o = i;
        } else {
          unite(i, o);
        }
        if (k == t.chain_root) break;
      }
    }
    // A term whose joint hangs below another term's variable moves with it (a foot held by
    // its leg alone still swings when a hand's chain turns the hips): one problem.
    for (int i = 0; i < n; ++i) {
      for (JointIndex k = s.parent(terms[static_cast<size_t>(i)].joint); k != kNoParent; k = s.parent(k)) {
        const int o = owner[static_cast<size_t>(k)];
        if (o >= 0) unite(i, o);
      }
    }
    ws.group_order_.clear();
    ws.group_end_.clear();
    for (int g = 0; g < n; ++g) {  // groups in order of their first term, terms in input order
      if (find(g) != g) continue;
      for (int i = g; i < n; ++i)
        if (find(i) == g) ws.group_order_.push_back(i);
      ws.group_end_.push_back(static_cast<int>(ws.group_order_.size()));
    }
    key.clear();
    for (const FrameTerm& t : terms) key.emplace_back(t.joint, t.chain_root);
    ws.grouping_skeleton_ = &s;
    ws.grouping_shared_root_ = shared_root;
  }
  ws.grouped_.clear();
  for (const int i : ws.group_order_) ws.grouped_.push_back(terms[static_cast<size_t>(i)]);
}

Status solve_frame(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                   std::span<Quat> local_rotations, Vec3& root_translation,
                   std::span<const Vec3> local_translations, SolveWorkspace& ws, SolveReport& out_report,
                   std::span<const Quat> start_rotations) {
  out_report = SolveReport{};
  MOTIONMILL_RETURN_IF_ERROR(check_solve_args(skeleton, terms, options, local_rotations, local_translations, ws));
  if (!start_rotations.empty() && start_rotations.size() != local_rotations.size())
    return error(ErrorCode::kInvalidArgument, "solve_frame: start_rotations: size " +
                                                  std::to_string(start_rotations.size()) + ", need 0 or " +
                                                  std::to_string(local_rotations.size()) + " (joints)");
  out_report.converged = true;
  if (terms.empty()) return {};
  SolveFrameAccess::group_terms(skeleton, terms, options.solve_root_translation, ws);
  // The pose of the joints on the terms' paths to the root, the only ones any group reads
  // (its variables, constrained joints and their parents); a third of a 31-joint body for
  // two planted feet. ws.moving_ is each group's own list again below.
  std::vector<char>& on_path = ws.moving_mark_;
  std::fill(on_path.begin(), on_path.end(), 0);
  for (const FrameTerm& t : terms)
    for (JointIndex k = t.joint; k != kNoParent && on_path[static_cast<size_t>(k)] == 0; k = skeleton.parent(k))
      on_path[static_cast<size_t>(k)] = 1;
  ws.moving_.clear();
  for (JointIndex k = 0; k < skeleton.num_joints(); ++k)
    if (on_path[static_cast<size_t>(k)] != 0) ws.moving_.push_back(k);
  pose_joints(skeleton, ws.moving_, local_rotations, root_translation, local_translations, ws.global_, ws.pos_);
  // Iterations of the slowest group (the groups would run side by side); costs summed.
  int begin = 0;
  for (const int end : ws.group_end_) {
    SolveReport r;
    SolveFrameAccess::solve_group(skeleton, std::span<const FrameTerm>(ws.grouped_).subspan(static_cast<size_t>(begin),
                                                                           static_cast<size_t>(end - begin)),
                options, local_rotations, root_translation, local_translations, ws, r, start_rotations);
    out_report.iterations = std::max(out_report.iterations, r.iterations);
    out_report.initial_cost += r.initial_cost;
    out_report.final_cost += r.final_cost;
    out_report.max_residual = std::max(out_report.max_residual, r.max_residual);
    out_report.converged = out_report.converged && r.converged;
    begin = end;
  }
  return {};
}

double frame_objective(const Skeleton& skeleton, std::span<const FrameTerm> terms, const SolverOptions& options,
                       std::span<const Quat> initial_rotations, const Vec3& initial_root,
                       std::span<const Quat> local_rotations, const Vec3& root_translation,
                       std::span<const Vec3> local_translations) {
  const auto nj = static_cast<size_t>(skeleton.num_joints());
  std::vector<Quat> global(nj);
  std::vector<Vec3> pos(nj);
  forward_kinematics_frame(skeleton, local_rotations, root_translation, local_translations, global, pos);
  double e = 0;
  for (size_t k = 0; k < nj; ++k) {
    const Mat3 d = local_rotations[k].toRotationMatrix() - initial_rotations[k].toRotationMatrix();
    e += d.squaredNorm();
  }
  if (options.solve_root_translation) {
    const double h = std::max(skeleton_size(skeleton), 1e-12);
    e += options.root_translation_weight / (h * h) * (root_translation - initial_root).squaredNorm();
  }
  for (const FrameTerm& t : terms) {
    const Vec3& x = pos[static_cast<size_t>(t.joint)];
    const double w = options.lambda * t.weight;
    if (t.kind == TermKind::kPoint) {
      e += w * (x - t.target).squaredNorm();
    } else {
      const double v = std::max(0.0, t.level - t.normal.dot(x));
      e += w * v * v;
    }
  }
  return e;
}

}  // namespace motionmill
