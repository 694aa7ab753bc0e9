// Levin-style colorization fill (include/unstack/depth/colorization.hpp).
#include "unstack/depth/colorization.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace unstack {
namespace {

double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

constexpr std::int32_t kKnown = -1;

}  // namespace

std::string to_string(ColorizationSystem system) {
  return system == ColorizationSystem::kToolbox ? "toolbox" : "energy";
}

ColorizationSystem parse_colorization_system(const std::string& name) {
  if (name == "toolbox") return ColorizationSystem::kToolbox;
  if (name == "energy") return ColorizationSystem::kEnergy;
  throw std::invalid_argument("unknown colorization system '" + name + "' (toolbox, energy)");
}

std::string to_string(ColorizationSolver solver) {
  switch (solver) {
    case ColorizationSolver::kConjugateGradient: return "cg";
    case ColorizationSolver::kSimplicialLdlt: return "ldlt";
  }
  return "?";
}

ColorizationSolver parse_colorization_solver(const std::string& name) {
  if (name == "cg") return ColorizationSolver::kConjugateGradient;
  if (name == "ldlt") return ColorizationSolver::kSimplicialLdlt;
  throw std::invalid_argument("unknown colorization solver '" + name + "' (cg, ldlt)");
}

DepthImage colorization_fill(const DepthImage& depth, const RgbImage& rgb,
                             const ColorizationConfig& config, ColorizationStats* stats) {
  if (depth.empty()) throw std::invalid_argument("colorization_fill: empty depth image");
  if (rgb.width() != depth.width() || rgb.height() != depth.height()) {
    throw std::invalid_argument("colorization_fill: depth is " + std::to_string(depth.width()) +
                                "x" + std::to_string(depth.height()) + " but RGB is " +
                                std::to_string(rgb.width()) + "x" + std::to_string(rgb.height()));
  }
  ColorizationStats local;
  ColorizationStats& st = stats ? *stats : local;
  st = ColorizationStats{};
  const double t0 = now_ms();
  const int w = depth.width();
  const int h = depth.height();
  const std::size_t n = depth.size();
  const float* d = depth.data();

  // Column index of every hole pixel, kKnown for valid pixels.
  std::vector<std::int32_t> col(n, kKnown);
  std::int32_t unknowns = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(d[i] > 0.0f) || !std::isfinite(d[i])) col[i] = unknowns++;
  }
  st.unknowns = static_cast<std::size_t>(unknowns);
  std::vector<float> out(d, d + n);
  for (float& z : out) {
    if (!(z > 0.0f) || !std::isfinite(z)) z = 0.0f;
  }
  if (unknowns == 0 || static_cast<std::size_t>(unknowns) == n) {
    // Nothing to fill, or nothing to fill from.
    st.assemble_ms = now_ms() - t0;
    return DepthImage(w, h, std::move(out));
  }

  // Grey image 0..1 (MATLAB rgb2gray weights on im2double).
  std::vector<double> grey(n);
  const Rgb8* c = rgb.data();
  for (std::size_t i = 0; i < n; ++i) {
    grey[i] = (0.2989 * c[i].r + 0.5870 * c[i].g + 0.1140 * c[i].b) / 255.0;
  }

  // H = A_u^T A_u accumulated per hole pixel over the 5x5 offsets it can couple to (two pixels of
  // one 3x3 row stencil are at most 2 apart in x and y); b = -A_u^T A_k d_k. For the toolbox's
  // system A holds the hole rows only (A_uu x_u = -A_uk d_k, solved through its normal equations:
  // the same solution, symmetric positive definite).
  std::vector<double> hacc(static_cast<std::size_t>(unknowns) * 25, 0.0);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
  const double log001 = std::log(0.01);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // Which rows: the toolbox's system has one per hole pixel; Levin's energy every row that
      // touches a hole.
      const int x0 = std::max(0, x - 1), x1 = std::min(w - 1, x + 1);
      const int y0 = std::max(0, y - 1), y1 = std::min(h - 1, y + 1);
      const bool row_is_hole = col[static_cast<std::size_t>(y) * w + x] != kKnown;
      if (config.system == ColorizationSystem::kToolbox && !row_is_hole) continue;
      bool touches = row_is_hole;
      for (int yy = y0; yy <= y1 && !touches; ++yy) {
        for (int xx = x0; xx <= x1; ++xx) {
          if (col[static_cast<std::size_t>(yy) * w + xx] != kKnown) {
            touches = true;
            break;
          }
        }
      }
      if (!touches) continue;
      const std::size_t r = static_cast<std::size_t>(y) * w + x;
      const double gr = grey[r];
      std::array<int, 9> px{};
      std::array<double, 9> wt{};
      int nw = 0;
      double sum = gr, sum2 = gr * gr, min_d2 = std::numeric_limits<double>::infinity();
      for (int yy = y0; yy <= y1; ++yy) {
        for (int xx = x0; xx <= x1; ++xx) {
          if (xx == x && yy == y) continue;
          const std::size_t s = static_cast<std::size_t>(yy) * w + xx;
          const double g = grey[s];
          sum += g;
          sum2 += g * g;
          min_d2 = std::min(min_d2, (g - gr) * (g - gr));
          px[nw] = static_cast<int>(s);
          wt[nw] = (g - gr) * (g - gr);
          ++nw;
        }
      }
      const double cnt = nw + 1;
      const double mean = sum / cnt;
      double csig = std::max(0.0, sum2 / cnt - mean * mean) * 0.6;
      csig = std::max(csig, -min_d2 / log001);
      csig = std::max(csig, 0.000002);
      double wsum = 0;
      for (int k = 0; k < nw; ++k) {
        wt[k] = std::exp(-wt[k] / csig);
        wsum += wt[k];
      }
      // The row's entries: +1 at r, -w at the neighbours. Split into holes and known depth.
      std::array<int, 10> upx{};
      std::array<double, 10> ucoef{};
      int nu = 0;
      double known = 0;  // sum over valid pixels of coefficient * depth
      auto add = [&](int p, double coef) {
        if (col[static_cast<std::size_t>(p)] == kKnown) {
          known += coef * d[p];
        } else {
          upx[nu] = p;
          ucoef[nu] = coef;
          ++nu;
        }
      };
      add(static_cast<int>(r), 1.0);
      for (int k = 0; k < nw; ++k) add(px[k], -wt[k] / wsum);
      for (int a = 0; a < nu; ++a) {
        const std::int32_t ca = col[static_cast<std::size_t>(upx[a])];
        const int ax = upx[a] % w, ay = upx[a] / w;
        rhs[ca] -= ucoef[a] * known;
        double* row = &hacc[static_cast<std::size_t>(ca) * 25];
        for (int b = 0; b < nu; ++b) {
          const int bx = upx[b] % w, by = upx[b] / w;
          row[(by - ay + 2) * 5 + (bx - ax + 2)] += ucoef[a] * ucoef[b];
        }
      }
    }
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(unknowns) * 12);
  std::vector<int> pixel_of(static_cast<std::size_t>(unknowns));
  for (std::size_t i = 0; i < n; ++i) {
    if (col[i] != kKnown) pixel_of[static_cast<std::size_t>(col[i])] = static_cast<int>(i);
  }
  for (std::int32_t a = 0; a < unknowns; ++a) {
    const int p = pixel_of[static_cast<std::size_t>(a)];
    const int ax = p % w, ay = p / w;
    const double* row = &hacc[static_cast<std::size_t>(a) * 25];
    for (int o = 0; o < 25; ++o) {
      if (row[o] == 0.0) continue;
      const int bx = ax + o % 5 - 2, by = ay + o / 5 - 2;
      const std::int32_t cb = col[static_cast<std::size_t>(by) * w + bx];
      trip.emplace_back(a, cb, row[o]);
    }
  }
  Eigen::SparseMatrix<double> hm(unknowns, unknowns);
  hm.setFromTriplets(trip.begin(), trip.end());
  st.nonzeros = static_cast<std::size_t>(hm.nonZeros());
  const double t1 = now_ms();
  st.assemble_ms = t1 - t0;

  Eigen::VectorXd sol;
  if (config.solver == ColorizationSolver::kSimplicialLdlt) {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt(hm);
    if (ldlt.info() != Eigen::Success) {
      throw std::runtime_error("colorization_fill: LDLT factorisation failed");
    }
    sol = ldlt.solve(rhs);
  } else {
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                             Eigen::IncompleteCholesky<double>>
        cg;
    cg.setTolerance(config.cg_tolerance);
    cg.setMaxIterations(config.cg_max_iterations);
    cg.compute(hm);
    if (cg.info() != Eigen::Success) {
      throw std::runtime_error("colorization_fill: incomplete Cholesky preconditioner failed");
    }
    sol = cg.solve(rhs);
    st.iterations = static_cast<int>(cg.iterations());
    st.residual = cg.error();
    if (cg.info() != Eigen::Success) {
      throw std::runtime_error("colorization_fill: conjugate gradient did not converge in " +
                               std::to_string(config.cg_max_iterations) + " iterations (residual " +
                               std::to_string(cg.error()) + ")");
    }
  }
  st.solve_ms = now_ms() - t1;
  // The least-squares energy has no maximum principle: far from the data the solution can
  // overshoot. Clamp to the range of the valid input depth.
  float lo = std::numeric_limits<float>::infinity(), hi = 0.0f;
  for (std::size_t i = 0; i < n; ++i) {
    if (col[i] == kKnown) {
      lo = std::min(lo, d[i]);
      hi = std::max(hi, d[i]);
    }
  }
  for (std::int32_t a = 0; a < unknowns; ++a) {
    out[static_cast<std::size_t>(pixel_of[static_cast<std::size_t>(a)])] =
        std::clamp(static_cast<float>(sol[a]), lo, hi);
  }
  return DepthImage(w, h, std::move(out));
}

}  // namespace unstack
