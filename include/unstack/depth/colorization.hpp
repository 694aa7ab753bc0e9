// The offline depth quality reference: Levin-style colorization fill (Levin, Lischinski, Weiss,
// "Colorization using optimization", SIGGRAPH 2004), as the NYU Depth v2 toolbox's
// fill_depth_colorization.m applies it to Kinect depth.
//
// Every pixel r gets weights to its 3x3 neighbours s (window radius 1) from the grey image g
// (0..1, Rec. 601 luma as MATLAB's rgb2gray): w_rs = exp(-(g_s - g_r)^2 / sigma_r), normalised to
// sum 1, where sigma_r = 0.6 * the grey variance over the window, at least -min_s (g_s - g_r)^2 /
// ln 0.01 and at least 2e-6 (the toolbox's constants). A is the matrix of rows
// x_r - sum_s w_rs x_s. The valid pixels are held at their input depth (the toolbox's "large
// weight on known pixels" in the limit of an infinite weight: they are returned bit for bit), and
// the holes solve
//  - kToolbox (default, what fill_depth_colorization.m and Levin's code solve): every hole is the
//    weighted mean of its neighbours, A_uu x_u = -A_uk d_k (rows and columns of the holes u and
//    the valid pixels k). A weighted mean: no value outside the range of the data around it;
//  - kEnergy: the least-squares minimum of Levin's energy J(x) = sum_r (x_r - sum_s w_rs x_s)^2
//    over every row, A_u^T A_u x_u = -A_u^T A_k d_k. Smoother, but it extrapolates slopes into
//    holes (it can overshoot the data).
// Both are solved as symmetric positive definite systems (kToolbox through its normal equations,
// the same solution), nonsingular whenever at least one pixel is valid. docs/DEPTH.md has the cost
// at VGA and the errors against exact depth.
//
// Depth in metres on the RGB grid, 0 = no reading. Not real-time (hundreds of milliseconds at VGA):
// an offline reference, not a pipeline stage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "unstack/core/image.hpp"

namespace unstack {

enum class ColorizationSystem : std::uint8_t {
  kToolbox,  ///< each hole the weighted mean of its neighbours (NYU toolbox, Levin's code)
  kEnergy,   ///< least-squares minimum of Levin's energy over every row
};

[[nodiscard]] std::string to_string(ColorizationSystem system);
/// Parses "toolbox" or "energy"; throws std::invalid_argument otherwise.
[[nodiscard]] ColorizationSystem parse_colorization_system(const std::string& name);

enum class ColorizationSolver : std::uint8_t {
  kConjugateGradient,  ///< Eigen ConjugateGradient, incomplete-Cholesky preconditioner
  kSimplicialLdlt,     ///< Eigen SimplicialLDLT (direct, AMD ordering)
};

[[nodiscard]] std::string to_string(ColorizationSolver solver);
/// Parses "cg" or "ldlt"; throws std::invalid_argument otherwise.
[[nodiscard]] ColorizationSolver parse_colorization_solver(const std::string& name);

struct ColorizationConfig {
  ColorizationSystem system = ColorizationSystem::kToolbox;
  ColorizationSolver solver = ColorizationSolver::kSimplicialLdlt;
  double cg_tolerance = 1e-6;   ///< relative residual at which conjugate gradient stops
  int cg_max_iterations = 2000;
};

struct ColorizationStats {
  std::size_t unknowns = 0;  ///< hole pixels solved for
  std::size_t nonzeros = 0;  ///< non-zeros of A_u^T A_u
  int iterations = 0;        ///< conjugate gradient iterations (0 for the direct solver)
  double residual = 0;       ///< conjugate gradient's estimated relative residual
  double assemble_ms = 0;    ///< building the system
  double solve_ms = 0;       ///< factorising and solving it
};

/// Fills every hole (0) of `depth` by the colorization energy above, guided by `rgb`. Valid pixels
/// keep their value exactly; filled values are clamped to the range of the valid input depth (the
/// energy system can overshoot; the toolbox system only by solver round-off). Throws std::invalid_argument when `depth` is empty or the sizes
/// differ; when no pixel is valid there is nothing to propagate and the result is all 0. Throws
/// std::runtime_error when the solver fails (conjugate gradient not converged within
/// cg_max_iterations, or a singular factorisation).
[[nodiscard]] DepthImage colorization_fill(const DepthImage& depth, const RgbImage& rgb,
                                           const ColorizationConfig& config = {},
                                           ColorizationStats* stats = nullptr);

}  // namespace unstack
