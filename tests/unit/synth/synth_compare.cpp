// synth_compare OUT.png SEED0 N PCD... : statistics of N synthetic frames (mixed scenes, seeds
// SEED0..SEED0+N-1) against real OSD frames, as a markdown table on stdout, and a side-by-side
// picture (synthetic RGB + depth above, the first real frame below, same depth colour scale).
// A tool for docs/SYNTH.md, not a test: it needs the shared real data.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "unstack/geometry/depth.hpp"
#include "unstack/io/source.hpp"
#include "unstack/synth/recording.hpp"

namespace {

using namespace unstack;

struct Stats {
  double frames = 0, valid = 0;
  std::vector<double> second_diff[3];  // |z(u-1) - 2 z(u) + z(u+1)|, smooth triplets, per depth bin
  double edges = 0, edges_with_gap = 0, gap_px = 0;
  std::vector<double> hist = std::vector<double>(17, 0.0);  // raw 300..1100 by 50, + invalid
};

// Depth in metres on the RGB grid, 0 = none.
void accumulate(const DepthImage& z, const DisparityModel& model, Stats& s) {
  s.frames += 1;
  std::size_t valid = 0;
  for (float v : z.pixels()) {
    if (v > 0) {
      ++valid;
      const int raw = model.to_raw(v);
      const int bin = std::clamp((raw - 300) / 50, 0, 15);
      s.hist[static_cast<std::size_t>(bin)] += 1;
    } else {
      s.hist[16] += 1;
    }
  }
  s.valid += static_cast<double>(valid) / static_cast<double>(z.size());
  for (int y = 0; y < z.height(); ++y) {
    const float* r = z.row(y);
    for (int x = 1; x + 1 < z.width(); ++x) {
      const float a = r[x - 1], b = r[x], c = r[x + 1];
      if (a <= 0 || b <= 0 || c <= 0) continue;
      if (std::abs(a - b) > 0.02f || std::abs(c - b) > 0.02f) continue;
      const int bin = b < 1.0f ? 0 : (b < 1.5f ? 1 : 2);
      s.second_diff[bin].push_back(std::abs(a - 2 * b + c));
    }
    // Depth edges: consecutive valid pixels (at most 8 apart) whose depths differ by > 5 cm.
    int last = -1;
    for (int x = 0; x < z.width(); ++x) {
      if (r[x] <= 0) continue;
      if (last >= 0 && x - last <= 9 && std::abs(r[x] - r[last]) > 0.05f) {
        s.edges += 1;
        s.gap_px += x - last - 1;
        s.edges_with_gap += x - last > 1 ? 1 : 0;
      }
      last = x;
    }
  }
}

double nonzero_share(const std::vector<double> (&v)[3]) {
  double n = 0, nz = 0;
  for (const auto& bin : v) {
    for (double x : bin) {
      n += 1;
      nz += x > 1e-6 ? 1 : 0;
    }
  }
  return n > 0 ? nz / n : 0;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

cv::Mat depth_colour(const DepthImage& z) {
  cv::Mat grey(z.height(), z.width(), CV_8UC1), out;
  for (int y = 0; y < z.height(); ++y) {
    for (int x = 0; x < z.width(); ++x) {
      const float v = z.at(x, y);
      grey.at<std::uint8_t>(y, x) =
          v > 0 ? static_cast<std::uint8_t>(std::clamp((v - 0.5f) / 2.0f, 0.0f, 1.0f) * 254 + 1)
                : 0;
    }
  }
  cv::applyColorMap(grey, out, cv::COLORMAP_JET);
  out.setTo(cv::Scalar(0, 0, 0), grey == 0);
  return out;
}

cv::Mat bgr(const RgbImage& c) {
  cv::Mat m(c.height(), c.width(), CV_8UC3);
  for (int y = 0; y < c.height(); ++y) {
    for (int x = 0; x < c.width(); ++x) {
      const Rgb8 p = c.at(x, y);
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(p.b, p.g, p.r);
    }
  }
  return m;
}

void print(const char* name, const Stats& s) {
  std::printf("| %s | %.0f | %.1f %% | %.2f / %.2f / %.2f mm | %.1f %% | %.1f %% | %.2f px |\n",
              name, s.frames, 100 * s.valid / s.frames, 1000 * median(s.second_diff[0]),
              1000 * median(s.second_diff[1]), 1000 * median(s.second_diff[2]),
              100 * nonzero_share(s.second_diff), 100 * s.edges_with_gap / std::max(s.edges, 1.0),
              s.gap_px / std::max(s.edges, 1.0));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: synth_compare OUT.png SEED0 N PCD...\n";
    return 2;
  }
  const std::uint64_t seed0 = std::stoull(argv[2]);
  const int n = std::stoi(argv[3]);
  const DisparityModel model = Calibration::nyu_default().disparity;
  Stats syn, real;
  cv::Mat syn_rgb, syn_depth, real_rgb, real_depth;
  for (int k = 0; k < n; ++k) {
    synth::SynthRecording rec(
        synth::parse_synth_spec("synth:" + std::to_string(seed0 + static_cast<std::uint64_t>(k))));
    const Frame f = *rec.next();
    const auto z = registered_depth(f, rec.info().calibration);
    accumulate(*z, model, syn);
    if (k == 0) {
      syn_rgb = bgr(*f.rgb());
      syn_depth = depth_colour(*z);
    }
  }
  for (int i = 4; i < argc; ++i) {
    auto rec = open_recording(std::string("pcd:") + argv[i]);
    const Frame f = *rec->next();
    const auto z = registered_depth(f, rec->info().calibration);
    accumulate(*z, model, real);
    if (i == 4) {
      real_rgb = bgr(*f.rgb());
      real_depth = depth_colour(*z);
    }
  }
  std::printf(
      "| frames | n | valid depth | median abs 2nd diff, z < 1 / 1-1.5 / >= 1.5 m "
      "| smooth triplets with 2nd diff != 0 | edges with a gap | mean gap at edges |\n"
      "|---|---|---|---|---|---|---|\n");
  print("synthetic", syn);
  print("real OSD", real);
  std::printf(
      "\nraw histogram (share of pixels; raw = NYU model of the metric depth)\n\n"
      "| raw bin | synthetic | real OSD |\n|---|---|---|\n");
  double ts = 0, tr = 0;
  for (int b = 0; b < 17; ++b) {
    ts += syn.hist[static_cast<std::size_t>(b)];
    tr += real.hist[static_cast<std::size_t>(b)];
  }
  for (int b = 0; b < 17; ++b) {
    const double a = syn.hist[static_cast<std::size_t>(b)] / ts;
    const double c = real.hist[static_cast<std::size_t>(b)] / tr;
    if (a < 0.0005 && c < 0.0005) continue;
    if (b == 16) {
      std::printf("| no depth | %.3f | %.3f |\n", a, c);
    } else {
      std::printf("| %d-%d | %.3f | %.3f |\n", 300 + 50 * b, 349 + 50 * b, a, c);
    }
  }
  if (const char* overlay = std::getenv("SYNTH_COMPARE_OVERLAY")) {
    cv::Mat blend;
    cv::addWeighted(syn_rgb, 0.5, syn_depth, 0.5, 0, blend);
    cv::imwrite(overlay, blend);
  }
  cv::Mat top, bottom, all;
  cv::hconcat(syn_rgb, syn_depth, top);
  cv::hconcat(real_rgb, real_depth, bottom);
  cv::putText(top, "synthetic (synth:" + std::to_string(seed0) + ")", {10, 30},
              cv::FONT_HERSHEY_SIMPLEX, 0.9, {255, 255, 255}, 2);
  cv::putText(bottom, "real OSD", {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.9, {255, 255, 255}, 2);
  cv::vconcat(top, bottom, all);
  cv::resize(all, all, {}, 0.5, 0.5, cv::INTER_AREA);
  cv::imwrite(argv[1], all);
  return 0;
}
