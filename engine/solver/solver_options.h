#pragma once
// Options and per-frame diagnostics of the refinement solver (DESIGN §5, job config [solver]).

namespace motionmill {

struct SolverOptions {
  enum class Method { kLevenbergMarquardt, kGradientDescent } method = Method::kLevenbergMarquardt;
  // soft: penalty lambda (the seed). hard: augmented Lagrangian, drives every residual
  // to ~0 where the body can reach (outer multiplier updates on top of the soft solve).
  enum class Mode { kSoft, kHard } mode = Mode::kSoft;
  double lambda = 1000;      // penalty scale; term weight = lambda * constraint weight * ramp
  int max_iterations = 100;  // inner iterations per solve (per outer step in hard mode)
  double tolerance = 1e-6;   // stop when the relative cost decrease of a step is below this
  bool solve_root_translation = false;
  // Extensions (not in the job config yet):
  // Prior weight of the root translation update, per (skeleton size)^2 (largest rest extent,
  // skeleton_size), so it is scale-free.
  double root_translation_weight = 1.0;
  // Hard mode: stop the outer loop once every residual is below this (length units).
  double residual_tolerance = 1e-10;
  int max_outer_iterations = 50;  // hard mode multiplier updates
  // Levenberg-Marquardt: start two-bone limb groups (a planted leg) from the prior minimum
  // over the poses that meet their point targets (limb_start.h) when that lowers the
  // objective; with no one-sided term active there, that is the result. Not with gradient
  // descent (the seed's method, kept as the baseline) or solve_root_translation.
  bool limb_start = true;
  // With limb_start: a standing leg whose prior is nearly straight bends its knee towards
  // the toes (limb_start.h, 2b). The prior alone is the same for a bend in any direction
  // there; its minimum lies sideways, on either side, and a clip's knee swung from one to
  // the other between frames. Off: the plain constrained minimum.
  bool knee_towards_toes = true;
};

// What one frame's solve did. A frame that does not converge is reported, not failed.
struct SolveReport {
  int iterations = 0;        // inner iterations summed over outer steps
  double initial_cost = 0;   // E at the transferred pose
  double final_cost = 0;     // E at the result (true residuals, no multiplier shift)
  double max_residual = 0;   // largest |e_c| at the result (length units)
  bool converged = false;
  // Filled by refine_clip: the angles (degrees) between each joint's local rotation as it
  // came in (the transfer's) and as solved, summed in joint order and the largest; 0 on a
  // frame the solve left as it was. The same angle_between the metrics used to take from
  // a copy of the whole transferred motion: here the two rotations are in cache.
  double deviation_sum_deg = 0;
  double max_deviation_deg = 0;
};

}  // namespace motionmill
