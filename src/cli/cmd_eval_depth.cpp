// unstack eval-depth SOURCE...: the real-time depth stage's filters and the offline colorization
// reference against the exact depth of synthetic scenes (docs/DEPTH.md describes the figures).
//
// For every frame of every `synth:` source: the Kinect-noised, quantised and holed depth the
// generator renders, registered to the RGB grid as the pipeline sees it, goes through each method;
// the exact depth on the RGB grid is a second, noise-free render of the same scene from the RGB
// camera (every RGB pixel gets the true depth of the surface it sees, and its instance label).
// Errors are binned by exact distance and by region: holes (no reading in the input), edges (valid
// input within kEdgeRadius pixels of an instance boundary) and the rest.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/depth/colorization.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/pnm.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/synth/renderer.hpp"

namespace unstack::cli {
namespace {

constexpr int kEdgeRadius = 3;     ///< "at an edge": within this many pixels of a label boundary
constexpr int kInventRadius = 5;   ///< window searched for the two sides' exact depths
constexpr int kCopyRadius = 8;     ///< window searched for a wrong reading an invented fill copies
constexpr const char* kColorization = "colorization";

struct EvalDepthOptions {
  std::vector<std::string> sources;
  int synth_test = 0;
  std::string filters = "none,box,joint-bilateral,guided,fgs,domain-transform,colorization";
  std::string solver = "ldlt";
  std::string system = "toolbox";
  double cg_tolerance = ColorizationConfig{}.cg_tolerance;
  int cg_max_iterations = ColorizationConfig{}.cg_max_iterations;
  int speckle_passes = DepthStageConfig{}.speckle_passes;
  std::string json;
  std::string dump;
};

/// Depth as grey for looking at (0.4 m black .. 4 m white, no depth red).
RgbImage depth_view(const DepthImage& d) {
  std::vector<Rgb8> px(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    const float z = d.data()[i];
    if (!(z > 0)) {
      px[i] = Rgb8{255, 0, 0};
      continue;
    }
    const auto g = static_cast<std::uint8_t>(std::clamp((z - 0.4) / 3.6, 0.0, 1.0) * 255.0);
    px[i] = Rgb8{g, g, g};
  }
  return RgbImage(d.width(), d.height(), std::move(px));
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Region x distance bin accumulators.
constexpr int kBins = 4;
const std::array<const char*, kBins + 1> kBinNames = {"<1m", "1-2m", "2-3m", ">3m", "all"};
/// Regions (disjoint but the last): seen pixels (a noise-free sensor would give them a depth) that
/// are holes in the input, valid at an edge, valid elsewhere; unseen pixels (outside the IR
/// camera's view or in a registration gap: no sensor reading can land there); "all" = the seen ones.
/// "hole-rt": the seen holes that the pipeline's default depth stage fills, so that every method
/// is compared on the same pixels.
const std::array<const char*, 6> kRegions = {"edge", "hole", "other", "unseen", "all", "hole-rt"};
constexpr int kAllRegion = 4;
constexpr int kRtHoleRegion = 5;
constexpr int kUnseenRegion = 3;

int bin_of(double z) { return std::min(kBins - 1, static_cast<int>(z)); }

struct Acc {
  std::size_t pixels = 0;  ///< pixels with exact depth in this cell
  std::size_t scored = 0;  ///< ... that the method gave a depth
  std::size_t bad = 0;      ///< ... wrong by more than max(1 cm, 3 sigma_z)
  double abs = 0, sq = 0;
  void add(double e, double tol) {
    ++scored;
    abs += std::abs(e);
    sq += e * e;
    if (std::abs(e) > tol) ++bad;
  }
  [[nodiscard]] double mae_mm() const { return scored ? 1000.0 * abs / scored : 0.0; }
  [[nodiscard]] double rmse_mm() const {
    return scored ? 1000.0 * std::sqrt(sq / static_cast<double>(scored)) : 0.0;
  }
  [[nodiscard]] double bad_share() const {
    return scored ? static_cast<double>(bad) / static_cast<double>(scored) : 0.0;
  }
  [[nodiscard]] double coverage() const {
    return pixels ? static_cast<double>(scored) / static_cast<double>(pixels) : 0.0;
  }
};

struct MethodFigures {
  std::array<std::array<Acc, kBins + 1>, 6> cells{};  ///< [region][bin]
  std::size_t filled = 0;            ///< input holes the method gave a depth
  std::size_t other_side = 0;        ///< ... near a boundary, wrong, at the other object's depth
  std::size_t between = 0;           ///< ... near a boundary, wrong, at neither side's depth
  std::size_t copied = 0;            ///< invented fills at the depth of a wrong input reading
  std::vector<double> ms;            ///< time per frame
};

/// Pixels within `r` (Chebyshev) of a set pixel.
std::vector<std::uint8_t> dilate(const std::vector<std::uint8_t>& m, int w, int h, int r) {
  std::vector<std::uint8_t> tmp(m.size(), 0), out(m.size(), 0);
  for (int y = 0; y < h; ++y) {
    int last = -1000000;  // last set x seen from the left
    std::vector<int> next(static_cast<std::size_t>(w), 1000000);
    int nx = 1000000;
    for (int x = w - 1; x >= 0; --x) {
      if (m[static_cast<std::size_t>(y) * w + x]) nx = x;
      next[static_cast<std::size_t>(x)] = nx;
    }
    for (int x = 0; x < w; ++x) {
      if (m[static_cast<std::size_t>(y) * w + x]) last = x;
      tmp[static_cast<std::size_t>(y) * w + x] =
          (x - last <= r || next[static_cast<std::size_t>(x)] - x <= r) ? 1 : 0;
    }
  }
  for (int x = 0; x < w; ++x) {
    int last = -1000000;
    std::vector<int> next(static_cast<std::size_t>(h), 1000000);
    int ny = 1000000;
    for (int y = h - 1; y >= 0; --y) {
      if (tmp[static_cast<std::size_t>(y) * w + x]) ny = y;
      next[static_cast<std::size_t>(y)] = ny;
    }
    for (int y = 0; y < h; ++y) {
      if (tmp[static_cast<std::size_t>(y) * w + x]) last = y;
      out[static_cast<std::size_t>(y) * w + x] =
          (y - last <= r || next[static_cast<std::size_t>(y)] - y <= r) ? 1 : 0;
    }
  }
  return out;
}

/// The exact depth and labels on the RGB grid: the scene rendered noise-free from the RGB camera.
struct ExactFrame {
  DepthImage depth;
  LabelImage labels;
};

class ExactRenderer {
 public:
  explicit ExactRenderer(const Calibration& c) : renderer_(rgb_camera(c), exact_options()) {
    // p_C = R_CD p_D + t_CD, so T_DC = (R_CD^T, -R_CD^T t_CD).
    T_DC_.linear() = c.R_CD.transpose();
    T_DC_.translation() = -c.R_CD.transpose() * c.t_CD;
  }
  [[nodiscard]] ExactFrame render(synth::Scene scene) const {
    scene.T_WD = scene.T_WD * T_DC_;
    synth::RenderedFrame r = renderer_.render(scene, 0);
    return {std::move(r.ideal_depth), std::move(r.depth_labels)};
  }

 private:
  static Calibration rgb_camera(const Calibration& c) {
    Calibration e = c;
    e.name = c.name + "-rgb-exact";
    e.depth = c.rgb;
    e.R_CD = Eigen::Matrix3d::Identity();
    e.t_CD = Eigen::Vector3d::Zero();
    return e;
  }
  static synth::RenderOptions exact_options() {
    synth::RenderOptions o;
    o.depth_noise = false;
    o.shadows = false;
    o.dropouts = false;
    o.rgb_noise = false;
    return o;
  }
  synth::KinectRenderer renderer_;
  Eigen::Isometry3d T_DC_ = Eigen::Isometry3d::Identity();
};

/// Scores one method's output on one frame.
void score(const DepthImage& out, const DepthImage& input, const ExactFrame& exact,
           const std::vector<std::uint8_t>& near_edge, const DepthImage& reachable,
           const DepthImage& realtime, MethodFigures& fig) {
  const int w = out.width(), h = out.height();
  const float* zo = out.data();
  const float* zi = input.data();
  const float* ze = exact.depth.data();
  const std::uint16_t* lab = exact.labels.data();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const double z = ze[i];
      if (!(z > 0)) continue;
      const bool hole = !(zi[i] > 0);
      const bool unseen = hole && !(reachable.data()[i] > 0);
      const int region = unseen ? kUnseenRegion : hole ? 1 : (near_edge[i] ? 0 : 2);
      const int all = unseen ? kUnseenRegion : kAllRegion;
      // A third cell for the seen holes the real-time stage fills.
      const int rt = region == 1 && realtime.data()[i] > 0 ? kRtHoleRegion : all;
      const int b = bin_of(z);
      // Each pixel once in its region, once in "all" (unseen: its region is not part of it), and
      // once in hole-rt when it is one.
      std::array<int, 3> regs = {region, all, rt};
      int nregs = 1;
      if (all != region) regs[static_cast<std::size_t>(nregs++)] = all;
      if (rt != all) regs[static_cast<std::size_t>(nregs++)] = rt;
      for (int k = 0; k < nregs; ++k) {
        for (int bb : {b, kBins}) ++fig.cells[static_cast<std::size_t>(regs[static_cast<std::size_t>(k)])][static_cast<std::size_t>(bb)].pixels;
      }
      if (!(zo[i] > 0)) continue;
      const double e = zo[i] - z;
      const double tol = std::max(0.01, 3.0 * kinect_sigma_z(z));
      for (int k = 0; k < nregs; ++k) {
        const int reg = regs[static_cast<std::size_t>(k)];
        for (int bb : {b, kBins}) fig.cells[static_cast<std::size_t>(reg)][static_cast<std::size_t>(bb)].add(e, tol);
      }
      if (region != 1) continue;  // invented depth: counted on the seen holes
      ++fig.filled;
      if (std::abs(e) <= tol) continue;
      // A wrong fill near a boundary: at another object's exact depth, or at neither side's.
      bool boundary = false, other = false;
      for (int yy = std::max(0, y - kInventRadius); yy <= std::min(h - 1, y + kInventRadius); ++yy) {
        for (int xx = std::max(0, x - kInventRadius); xx <= std::min(w - 1, x + kInventRadius);
             ++xx) {
          const std::size_t j = static_cast<std::size_t>(yy) * w + xx;
          if (lab[j] == lab[i] || !(ze[j] > 0)) continue;
          boundary = true;
          if (std::abs(zo[i] - ze[j]) <= tol) other = true;
        }
      }
      if (!boundary) continue;
      ++(other ? fig.other_side : fig.between);
      // Copied: the fill is within tolerance of a wrong reading (itself off its exact depth by
      // more than the tolerance) within the depth stage's fill reach (8 px).
      bool copied = false;
      for (int yy = std::max(0, y - kCopyRadius); yy <= std::min(h - 1, y + kCopyRadius) && !copied;
           ++yy) {
        for (int xx = std::max(0, x - kCopyRadius); xx <= std::min(w - 1, x + kCopyRadius); ++xx) {
          const std::size_t j = static_cast<std::size_t>(yy) * w + xx;
          if (!(zi[j] > 0) || !(ze[j] > 0)) continue;
          const double tj = std::max(0.01, 3.0 * kinect_sigma_z(ze[j]));
          if (std::abs(zi[j] - ze[j]) > tj && std::abs(zo[i] - zi[j]) <= tol) {
            copied = true;
            break;
          }
        }
      }
      if (copied) ++fig.copied;
    }
  }
}

std::vector<std::string> expand_sources(const EvalDepthOptions& o) {
  std::vector<std::string> s = o.sources;
  for (int k = 0; k < o.synth_test; ++k) s.push_back("synth:" + std::to_string(10 * k + 9));
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run_eval_depth(const EvalDepthOptions& o) {
  const std::vector<std::string> sources = expand_sources(o);
  if (sources.empty()) throw UsageError("eval-depth: give at least one SOURCE or --synth-test N");
  const std::vector<std::string> methods = split_list(o.filters);
  if (methods.empty()) throw UsageError("--filters: empty list");
  for (const std::string& m : methods) {
    if (m == kColorization) continue;
    try {
      (void)parse_depth_filter(m);
    } catch (const std::invalid_argument&) {
      throw UsageError("--filters: unknown method '" + m +
                       "' (none, box, joint-bilateral, guided, fgs, domain-transform, colorization)");
    }
  }
  ColorizationConfig ccfg;
  ccfg.cg_tolerance = o.cg_tolerance;
  ccfg.cg_max_iterations = o.cg_max_iterations;
  try {
    ccfg.system = parse_colorization_system(o.system);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--colorization-system: ") + e.what());
  }
  try {
    ccfg.solver = parse_colorization_solver(o.solver);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--colorization-solver: ") + e.what());
  }
  std::vector<synth::SynthSpec> specs;
  for (const std::string& s : sources) {
    if (s.rfind("synth:", 0) != 0) {
      throw InputError(s, "eval-depth needs exact depth: only synth: sources have it");
    }
    specs.push_back(synth::parse_synth_spec(s));
  }
  std::size_t total = 0;
  for (const auto& s : specs) total += static_cast<std::size_t>(s.frames);

  std::map<std::string, MethodFigures> figs;
  install_interrupt_handlers();
  Progress progress("eval-depth", total);
  std::size_t done = 0;
  nlohmann::json jsources = nlohmann::json::array();
  std::size_t agree = 0, compared = 0;
  for (std::size_t si = 0; si < specs.size(); ++si) {
    const synth::SynthRecording rec(specs[si]);
    jsources.push_back(rec.info().location);
    const Calibration& calib = rec.info().calibration;
    const ExactRenderer exact_renderer(calib);
    const DisparityConverter converter(calib.disparity);
    const DepthRegistrar registrar(calib);
    DepthStageConfig default_config;
    default_config.speckle_passes = o.speckle_passes;
    const DepthStage default_stage(calib, default_config);
    std::map<std::string, std::unique_ptr<DepthStage>> stages;
    for (const std::string& m : methods) {
      if (m == kColorization) continue;
      DepthStageConfig c = default_config;
      c.filter = parse_depth_filter(m);
      stages[m] = std::make_unique<DepthStage>(calib, c);
    }
    for (std::size_t fi = 0; fi < rec.size(); ++fi) {
      if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
      progress.update(done++);
      // The frame as SynthRecording::frame() builds it, with its noise-free layers.
      const synth::RenderedFrame rf = rec.render(fi);
      const ExactFrame exact = exact_renderer.render(rec.sequence().at(static_cast<int>(fi)));
      const DepthImage input = registrar.register_disparity(rf.raw, converter);
      const DepthImage reachable = registrar.register_depth(rf.ideal_depth);
      const RgbImage& rgb = rf.rgb;
      if (exact.depth.width() != input.width() || exact.depth.height() != input.height()) {
        throw InputError(sources[si], "exact depth and registered depth differ in size",
                         static_cast<std::int64_t>(fi));
      }
      // The exact render's labels against the frame's own (RGB-grid) labels: a check that the
      // exact depth is of the same surfaces, pixel for pixel.
      for (std::size_t i = 0; i < input.size(); ++i) {
        agree += exact.labels.data()[i] == rf.labels.data()[i] ? 1 : 0;
      }
      compared += input.size();
      std::vector<std::uint8_t> boundary(input.size(), 0);
      const int w = input.width(), h = input.height();
      const std::uint16_t* lab = exact.labels.data();
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * w + x;
          if ((x + 1 < w && lab[i + 1] != lab[i]) || (y + 1 < h && lab[i + w] != lab[i])) {
            boundary[i] = 1;
            if (x + 1 < w && lab[i + 1] != lab[i]) boundary[i + 1] = 1;
            if (y + 1 < h && lab[i + w] != lab[i]) boundary[i + w] = 1;
          }
        }
      }
      const std::vector<std::uint8_t> near_edge = dilate(boundary, w, h, kEdgeRadius - 1);
      if (si == 0 && fi == 0) {
        // One untimed run of each method first (OpenCV's lazy initialisation, first-touch pages).
        for (const std::string& m : methods) {
          if (m != kColorization) (void)stages[m]->filter(input, rgb);
        }
      }
      const DepthImage realtime = default_stage.filter(input, rgb);
      for (const std::string& m : methods) {
        const double t0 = now_ms();
        const DepthImage out = m == kColorization ? colorization_fill(input, rgb, ccfg)
                                                  : stages[m]->filter(input, rgb);
        figs[m].ms.push_back(now_ms() - t0);
        if (!o.dump.empty()) {
          const std::string stem = o.dump + "/" + std::to_string(specs[si].seed) + "_" +
                                   std::to_string(fi) + "_";
          pnm::write_p6(stem + m + ".ppm", depth_view(out));
          if (m == methods.front()) {
            pnm::write_p6(stem + "input.ppm", depth_view(input));
            pnm::write_p6(stem + "exact.ppm", depth_view(exact.depth));
            pnm::write_p6(stem + "rgb.ppm", rgb);
          }
        }
        score(out, input, exact, near_edge, reachable, realtime, figs[m]);
      }
    }
  }
  progress.finish();

  // Table: per method and region, coverage and MAE / RMSE (mm) per distance bin.
  std::printf("%-17s %-7s %6s", "method", "region", "cover");
  for (const char* b : kBinNames) std::printf(" %15s", (std::string("MAE/RMSE ") + b).c_str());
  std::printf(" %6s\n", "bad");
  nlohmann::json j;
  j["sources"] = jsources;
  j["frames"] = total;
  j["edge_radius_px"] = kEdgeRadius;
  j["colorization_solver"] = o.solver;
  j["colorization_system"] = o.system;
  j["exact_label_agreement"] =
      compared ? static_cast<double>(agree) / static_cast<double>(compared) : 0.0;
  for (const std::string& m : methods) {
    const MethodFigures& fg = figs[m];
    for (std::size_t r = 0; r < kRegions.size(); ++r) {
      std::printf("%-17s %-7s %6.3f", m.c_str(), kRegions[r], fg.cells[r][kBins].coverage());
      for (std::size_t b = 0; b <= kBins; ++b) {
        const Acc& a = fg.cells[r][b];
        char cell[32];
        std::snprintf(cell, sizeof cell, "%.1f/%.1f", a.mae_mm(), a.rmse_mm());
        std::printf(" %15s", a.scored ? cell : "-");
        j["methods"][m]["regions"][kRegions[r]][kBinNames[b]] = {
            {"pixels", a.pixels},   {"scored", a.scored},   {"coverage", a.coverage()},
            {"mae_mm", a.mae_mm()}, {"rmse_mm", a.rmse_mm()}, {"bad_share", a.bad_share()}};
      }
      std::printf(" %6.3f\n", fg.cells[r][kBins].bad_share());
    }
  }
  std::printf("\n%-17s %10s %10s %10s %10s %10s %9s %9s\n", "method", "filled", "invented",
              "other-side", "between", "copied", "ms median", "ms mean");
  for (const std::string& m : methods) {
    const MethodFigures& fg = figs[m];
    const double fd = fg.filled ? static_cast<double>(fg.filled) : 1.0;
    double mean = 0;
    for (double t : fg.ms) mean += t;
    mean = fg.ms.empty() ? 0.0 : mean / static_cast<double>(fg.ms.size());
    const double inv = static_cast<double>(fg.other_side + fg.between) / fd;
    std::printf("%-17s %10zu %10.4f %10.4f %10.4f %10.4f %9.2f %9.2f\n", m.c_str(), fg.filled,
                inv, static_cast<double>(fg.other_side) / fd, static_cast<double>(fg.between) / fd,
                static_cast<double>(fg.copied) / fd, median(fg.ms), mean);
    j["methods"][m]["filled"] = fg.filled;
    j["methods"][m]["invented_share"] = inv;
    j["methods"][m]["other_side_share"] = static_cast<double>(fg.other_side) / fd;
    j["methods"][m]["between_share"] = static_cast<double>(fg.between) / fd;
    j["methods"][m]["copied_share"] = static_cast<double>(fg.copied) / fd;
    j["methods"][m]["ms_median"] = median(fg.ms);
    j["methods"][m]["ms_mean"] = mean;
  }
  if (!o.json.empty()) write_json_file(o.json, j);
  return 0;
}

// Registered by hand: the command's name has a hyphen, which UNSTACK_COMMAND cannot spell.
const bool eval_depth_registered = register_command(
    {"eval-depth", "Score the depth filters and the colorization fill against exact synthetic depth",
     [](CLI::App& app) {
       auto o = std::make_shared<EvalDepthOptions>();
       app.add_option("sources", o->sources,
                      "synth:SEED[:KIND[:FRAMES]] sources (exact depth is known only for these)");
       app.add_option("--synth-test", o->synth_test,
                      "Also the first N seeds of the synthetic test split (9, 19, 29, ...)")
           ->check(CLI::NonNegativeNumber);
       app.add_option("--filters", o->filters,
                      "Comma-separated methods: none, box, joint-bilateral, guided, fgs, "
                      "domain-transform, colorization (default: all)");
       app.add_option("--colorization-solver", o->solver, "cg or ldlt (default ldlt)");
       app.add_option("--colorization-system", o->system,
                      "toolbox (each hole the weighted mean of its neighbours, as the NYU "
                      "toolbox; default) or energy (least squares over every row)");
       app.add_option("--cg-tolerance", o->cg_tolerance,
                      "Conjugate gradient: relative residual to stop at")
           ->check(CLI::PositiveNumber);
       app.add_option("--cg-max-iterations", o->cg_max_iterations,
                      "Conjugate gradient: iterations before giving up (exit 1)")
           ->check(CLI::PositiveNumber);
       app.add_option("--speckle-passes", o->speckle_passes,
                      "Passes of the depth stage's speckle rule, every method and the hole-rt "
                      "region's default stage (default " +
                          std::to_string(DepthStageConfig{}.speckle_passes) + ")")
           ->check(CLI::Range(1, 8));
       app.add_option("--json", o->json, "Write the figures as JSON to this file");
       app.add_option("--dump", o->dump,
                      "Write SEED_FRAME_{rgb,input,exact,METHOD}.ppm to this existing directory "
                      "(depth as grey, 0.4 m black to 4 m white, no depth red)");
       app.footer(
           app.get_footer() + "\n\n"
           "Regions: hole = no reading in the noisy input (seen: a noise-free sensor reads it);\n"
           "unseen = a hole no reading can reach (outside the IR view, registration gap); edge =\n"
           "valid input within 3 px of an instance boundary; other = the rest; all = edge + hole +\n"
           "other; hole-rt = the seen holes the default depth stage fills (every method on the same\n"
           "pixels). cover = share given a depth; bad = share of those wrong by more than\n"
           "max(1 cm, 3 sigma_z). invented = share of filled holes that lie within\n"
           "5 px of a boundary and are bad: at the other\n"
           "object's depth (other-side) or at neither side's (between); copied = the invented fills\n"
           "within tolerance of a wrong reading (itself bad) within 8 px. Time: the filter alone.");
       return [o] { return run_eval_depth(*o); };
     }});

}  // namespace
}  // namespace unstack::cli
