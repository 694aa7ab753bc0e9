// unstack track SOURCE --target T [--out FILE.jsonl]: finds the target and follows it through the
// frames, one JSON line per frame (docs/TARGET.md): found / tracked / lost, confidence, regions,
// bbox, cost. A summary goes to stderr. The segmentation runs on every frame (its cost is not
// part of the tracker's `ms`).
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/target/tracker.hpp"

namespace unstack::cli {
namespace {

struct TrackOptions {
  SourceOptions source;
  std::string target;
  std::string out;
  std::string templates;
  std::size_t max_frames = 0;
  int lost_retry = 3;
};

int run_track(const TrackOptions& o) {
  const target::TargetSpec spec = target::parse_target(o.target);  // usage error: exit 2
  target::TrackerConfig config;
  if (o.lost_retry < 1) throw target::SpecError("--lost-retry must be at least 1");
  config.lost_retry_frames = o.lost_retry;
  target::TargetTracker tracker(spec, config,
                                o.templates.empty() ? target::default_templates_dir() : o.templates);
  auto rec = open_source(o.source);
  SegmenterConfig seg_config;
  set_segmenter_models(seg_config);
  const Segmenter segmenter(rec->info().calibration, seg_config);
  std::ofstream file;
  if (!o.out.empty()) {
    file.open(o.out);
    if (!file) throw InputError(o.out, "cannot write the output file");
  }
  std::ostream& out = o.out.empty() ? std::cout : file;
  install_interrupt_handlers();
  const std::size_t total = o.max_frames ? std::min(o.max_frames, rec->size()) : rec->size();
  Progress progress("track", total);
  std::size_t n = 0, found = 0, tracked = 0, lost = 0, sift = 0;
  std::vector<double> track_ms, sift_ms;
  while (n < total) {
    if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
    progress.update(n);
    std::optional<Frame> f;
    try {
      f = rec->next();
    } catch (const FrameError& e) {
      std::fprintf(stderr, "skipping corrupt frame: %s\n", e.what());
      ++n;
      continue;
    }
    if (!f) break;
    const Segmentation seg = segmenter.segment(*f);
    const target::TargetState s = tracker.update(*f, seg);
    nlohmann::json j = s.to_json();
    j["index"] = n;
    out << j.dump() << '\n';
    out.flush();
    found += s.status == target::TrackStatus::kFound;
    tracked += s.status == target::TrackStatus::kTracked;
    lost += s.status == target::TrackStatus::kLost;
    if (s.sift_ran) {
      ++sift;
      sift_ms.push_back(s.ms);
    } else if (s.status == target::TrackStatus::kTracked) {
      track_ms.push_back(s.ms);
    }
    ++n;
  }
  progress.finish();
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::fprintf(stderr,
               "track %s: %zu frames: %zu found, %zu tracked, %zu lost; SIFT ran on %zu "
               "(median %.1f ms), tracking median %.2f ms\n",
               o.target.c_str(), n, found, tracked, lost, sift, median(sift_ms), median(track_ms));
  return 0;
}

}  // namespace

UNSTACK_COMMAND(track, "Find the target object and follow it through the frames (JSON lines)",
                [](CLI::App& app) {
                  auto o = std::make_shared<TrackOptions>();
                  add_source_options(app, o->source);
                  app.add_option("--target", o->target,
                                 "region:N, px:X,Y, label:N or template:NAME (config/templates/"
                                 "NAME.png, or a path to an image)")
                      ->required();
                  app.add_option("--out", o->out, "JSON lines file (default: stdout)");
                  app.add_option("--templates", o->templates,
                                 "Folder of named templates (default: config/templates)");
                  app.add_option("--max-frames", o->max_frames, "Stop after this many frames");
                  app.add_option("--lost-retry", o->lost_retry,
                                 "While lost, run the SIFT detection every N-th frame (default 3)");
                  return [o] { return run_track(*o); };
                });

}  // namespace unstack::cli
