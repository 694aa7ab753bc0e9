// unstack eval-segment SOURCE...: scores the segmenter and PCL's pipelines against the instance
// labels of labelled recordings (OSD convention, unstack/segment/evaluation.hpp), per category
// and overall, with the time each method took. docs/SEGMENTATION.md describes the figures; with
// several sources (or --synth-test N) the figures are pooled over all their objects
// (docs/DEPTH.md has the synthetic test split). Synthetic labels (object ids) are mapped to the OSD
// convention first: a graspable object k gets 10 (k + 1), the floor, walls, table and hand 1
// (not scored), so the same scorer serves both.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/segment/evaluation.hpp"
#include "unstack/segment/pcl_baselines.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::cli {
namespace {

struct EvalOptions {
  std::vector<std::string> sources;
  std::string calibration;
  int synth_test = 0;
  std::vector<std::size_t> frames;
  bool pcl = true;
  std::string json;
  std::string filter = to_string(DepthStageConfig{}.filter);
  std::vector<std::string> set;  ///< NAME=VALUE overrides of SegmenterConfig
  std::string edge_model;        ///< --edge-model: empty = the committed model, "none" = rules
  std::string region_model;      ///< --region-model: empty = the committed model, "none" = off
};

/// Applies "name=value" to the numeric SegmenterConfig fields (for parameter studies).
void apply_setting(SegmenterConfig& c, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) throw UsageError("--set expects NAME=VALUE: " + kv);
  const std::string k = kv.substr(0, eq);
  double v = 0;
  try {
    std::size_t used = 0;
    v = std::stod(kv.substr(eq + 1), &used);
    if (used != kv.size() - eq - 1) throw std::invalid_argument("trailing characters");
  } catch (const std::exception&) {
    throw UsageError("--set " + kv + ": the value is not a number");
  }
  std::map<std::string, double*> d = {{"depth_abs", &c.depth_abs},
                                      {"depth_rel", &c.depth_rel},
                                      {"smooth_angle_deg", &c.smooth_angle_deg},
                                      {"crease_angle_deg", &c.crease_angle_deg},
                                      {"flat_angle_deg", &c.flat_angle_deg},
                                      {"concave_tolerance_deg", &c.concave_tolerance_deg},
                                      {"min_contact", &c.min_contact},
                                      {"occlusion_contact", &c.occlusion_contact},
                                      {"convex_clear", &c.convex_clear},
                                      {"continuous_fold_contact", &c.continuous_fold_contact},
                                      {"coplanar_contact", &c.coplanar_contact},
                                      {"growth_chroma", &c.growth_chroma},
                                      {"growth_chroma_first", &c.growth_chroma_first},
                                      {"colour_fill_chroma", &c.colour_fill_chroma},
                                      {"colour_fill_level", &c.colour_fill_level},
                                      {"colour_fill_share", &c.colour_fill_share},
                                      {"level_split_colour", &c.level_split_colour},
                                      {"level_split_extent", &c.level_split_extent},
                                      {"level_split_occluded", &c.level_split_occluded},
                                      {"planar_rms", &c.planar_rms},
                                      {"fold_fit", &c.fold_fit},
                                      {"group_fold_fit", &c.group_fold_fit},
                                      {"planar_min_width", &c.planar_min_width},
                                      {"enclosed_share", &c.enclosed_share},
                                      {"plane_distance", &c.plane_distance},
                                      {"plane_angle_deg", &c.plane_angle_deg},
                                      {"interior_share", &c.interior_share},
                                      {"interior_piece_touch", &c.interior_piece_touch},
                                      {"interior_concavity", &c.interior_concavity},
                                      {"interior_margin", &c.interior_margin},
                                      {"interior_inside", &c.interior_inside},
                                      {"interior_near_quantile", &c.interior_near_quantile},
                                      {"interior_width_slack", &c.interior_width_slack},
                                      {"occluded_max_gap", &c.occluded_max_gap},
                                      {"occluded_angle_deg", &c.occluded_angle_deg},
                                      {"occluded_corner_deg", &c.occluded_corner_deg},
                                      {"occluded_corner_top", &c.occluded_corner_top},
                                      {"region_same", &c.region_same},
                                      {"orphan_patch_height", &c.orphan_patch_height},
                                      {"edge_same", &c.edge_same},
                                      {"edge_different", &c.edge_different},
                                      {"sigma_colour", &c.depth.sigma_colour},
                                      {"dt_sigma_space", &c.depth.dt_sigma_space},
                                      {"dt_sigma_colour", &c.depth.dt_sigma_colour},
                                      {"min_support", &c.depth.min_support},
                                      {"spread_abs", &c.depth.spread_abs},
                                      {"spread_rel", &c.depth.spread_rel}};
  if (auto it = d.find(k); it != d.end()) {
    *it->second = v;
  } else if (k == "crease_baseline") {
    c.crease_baseline = static_cast<int>(v);
  } else if (k == "colour_fill_distance") {
    c.colour_fill_distance = static_cast<int>(v);
  } else if (k == "colour_spares_convex_folds") {
    c.colour_spares_convex_folds = v != 0.0;
  } else if (k == "colour_spares_one_plane") {
    c.colour_spares_one_plane = v != 0.0;
  } else if (k == "parallel_face_pixels") {
    c.parallel_face_pixels = static_cast<std::size_t>(v);
  } else if (k == "join_strip_groups") {
    c.join_strip_groups = v != 0.0;
  } else if (k == "interior_pieces") {
    c.interior_pieces = v != 0.0;
  } else if (k == "interior_oriented_footprint") {
    c.interior_oriented_footprint = v != 0.0;
  } else if (k == "occluded_max_pixels") {
    c.occluded_max_pixels = static_cast<int>(v);
  } else if (k == "occluded_min_lines") {
    c.occluded_min_lines = static_cast<int>(v);
  } else if (k == "radius") {
    c.depth.radius = static_cast<int>(v);
  } else if (k == "dt_iterations") {
    c.depth.dt_iterations = static_cast<int>(v);
  } else if (k == "speckle_radius") {
    c.depth.speckle_radius = static_cast<int>(v);
  } else if (k == "speckle_passes") {
    c.depth.speckle_passes = static_cast<int>(v);
  } else if (k == "speckle_sparse") {
    c.depth.speckle_sparse = v;
  } else if (k == "fill_radius") {
    c.depth.fill_radius = static_cast<int>(v);
  } else if (k == "normal_radius") {
    c.depth.normal_radius = static_cast<int>(v);
  } else if (k == "min_region_pixels") {
    c.min_region_pixels = static_cast<std::size_t>(v);
  } else if (k == "fill_passes") {
    c.fill_passes = static_cast<int>(v);
  } else if (k == "region_fill_floor") {
    c.region_fill_floor = static_cast<std::size_t>(v);
  } else if (k == "orphan_patch_pixels") {
    c.orphan_patch_pixels = static_cast<std::size_t>(v);
  } else if (k == "min_patch_pixels") {
    c.min_patch_pixels = static_cast<std::size_t>(v);
  } else {
    throw UsageError("--set: unknown parameter '" + k + "'");
  }
}

/// The scene number of an OSD file (learn17.pcd -> 17), else the frame index.
int scene_number(const Frame& f) {
  const std::string stem = std::filesystem::path(f.origin().file).stem().string();
  std::size_t i = stem.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(stem[i - 1]))) --i;
  if (i < stem.size()) return std::stoi(stem.substr(i));
  return static_cast<int>(f.origin().index);
}

/// Synthetic instance labels (object ids) in the OSD convention, and each scored object's
/// categories: its kind (box, book, can, bowl, tray, plate) and "stacked" when it rests on, or
/// carries, another graspable object.
LabelImage synth_truth(const LabelImage& ids, const synth::Scene& scene,
                       std::map<std::uint16_t, std::vector<std::string>>& categories) {
  std::vector<std::uint16_t> t(ids.size(), 0);
  auto scored = [&](int id) {
    if (id < 1 || id > static_cast<int>(scene.objects.size())) return false;
    const synth::SceneObject& ob = scene.object(id);
    return ob.structure == StructureClass::kGraspable && ob.kind != synth::ObjectKind::kHand;
  };
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const int id = ids.data()[i];
    if (id == 0) continue;
    t[i] = scored(id) ? static_cast<std::uint16_t>(10 * (id + 1)) : std::uint16_t{1};
  }
  for (const synth::SceneObject& ob : scene.objects) {
    if (!scored(ob.id)) continue;
    auto& c = categories[static_cast<std::uint16_t>(ob.id + 1)];
    c.emplace_back(synth::to_string(ob.kind));
    for (const synth::SupportLink& l : scene.active_links()) {
      if (l.type != synth::SupportType::kBelow) continue;
      if ((l.supported == ob.id && scored(l.supporter)) ||
          (l.supporter == ob.id && scored(l.supported))) {
        c.emplace_back("stacked");
        break;
      }
    }
  }
  return LabelImage(ids.width(), ids.height(), std::move(t));
}

/// Each object's score, and (when `depth` is given) its mean depth over its pixels with depth.
nlohmann::json per_object_json(const std::vector<ObjectScore>& scores, const LabelImage& truth,
                               const DepthImage& depth,
                               const std::map<std::uint16_t, std::vector<std::string>>& cats) {
  std::map<std::uint16_t, std::pair<double, std::size_t>> z;
  if (depth.size() == truth.size()) {
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const float d = depth.data()[i];
      if (d > 0 && std::isfinite(d)) {
        auto& [sum, n] = z[static_cast<std::uint16_t>(truth.data()[i] / 10u)];
        sum += d;
        ++n;
      }
    }
  }
  nlohmann::json out = nlohmann::json::array();
  for (const ObjectScore& os : scores) {
    nlohmann::json o = {{"object", os.object},       {"pixels", os.pixels},
                        {"best_iou", os.best_iou},   {"best_region", os.best_region},
                        {"over", os.over},           {"under", os.under},
                        {"under_with", os.under_with}};
    if (const auto it = cats.find(os.object); it != cats.end()) o["categories"] = it->second;
    const auto it = z.find(os.object);
    const std::size_t n = it == z.end() ? 0 : it->second.second;  // pixels with depth
    if (n > 0) o["mean_depth"] = it->second.first / static_cast<double>(n);
    if (depth.size() == truth.size()) {
      // The share of the object's pixels the depth stage gives a depth (after filling): an
      // object mostly without depth (outside the depth camera's view, IR-dark) has no region.
      o["depth_share"] = os.pixels ? static_cast<double>(n) / static_cast<double>(os.pixels) : 0.0;
    }
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<std::string> expand_sources(const EvalOptions& o) {
  std::vector<std::string> s = o.sources;
  for (int k = 0; k < o.synth_test; ++k) s.push_back("synth:" + std::to_string(10 * k + 9));
  return s;
}

int run_eval(const EvalOptions& o) {
  const std::vector<std::string> sources = expand_sources(o);
  if (sources.empty()) {
    throw UsageError("eval-segment: no source: give SOURCE... or --synth-test N");
  }
  std::vector<std::string> methods = {"unstack"};
  if (o.pcl) {
    methods.emplace_back("pcl-planes-occ");
    methods.emplace_back("pcl-supervoxel-lccp");
  }
  // scores[method][category] and the time per method.
  std::map<std::string, std::map<std::string, std::vector<ObjectScore>>> scores;
  std::map<std::string, double> time_ms;
  nlohmann::json per_frame = nlohmann::json::array();
  nlohmann::json locations = nlohmann::json::array();
  std::vector<std::unique_ptr<Recording>> recs;
  std::size_t total = 0;
  for (const std::string& src : sources) {
    recs.push_back(open_source(SourceOptions{src, o.calibration}));
    if (!recs.back()->info().has_labels) {
      throw InputError(recs.back()->info().location,
                       "the recording has no instance labels to score against");
    }
    locations.push_back(recs.back()->info().location);
    total += o.frames.empty() ? recs.back()->size() : o.frames.size();
  }
  const auto edge_model = edge_model_option(o.edge_model);
  const auto region_model = region_model_option(o.region_model);
  install_interrupt_handlers();
  Progress progress("eval-segment", total);
  std::size_t done = 0;
  for (std::size_t si = 0; si < recs.size(); ++si) {
    Recording& rec = *recs[si];
    const auto* synth_rec = dynamic_cast<const synth::SynthRecording*>(&rec);
    SegmenterConfig config;
    config.depth.filter = parse_depth_filter(o.filter);
    for (const std::string& kv : o.set) apply_setting(config, kv);
    config.edge_model = edge_model;
    config.region_model = region_model;
    const Segmenter segmenter(rec.info().calibration, config);
    const DepthStage raw_stage(rec.info().calibration, DepthStageConfig{DepthFilter::kNone});
    std::vector<std::size_t> frames = o.frames;
    if (frames.empty()) {
      for (std::size_t i = 0; i < rec.size(); ++i) frames.push_back(i);
    }
    for (std::size_t idx : frames) {
      if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
      progress.update(done++);
      if (idx >= rec.size()) {
        throw InputError(rec.info().location, "--frames: no frame " + std::to_string(idx) +
                                                  " (the recording has " +
                                                  std::to_string(rec.size()) + ")");
      }
      rec.seek(idx);
      const auto f = rec.next();
      if (!f || !f->labels()) continue;
      const int scene = scene_number(*f);
      // Categories: OSD by scene number; synthetic per object (kind, stacked).
      std::string cat = synth_rec ? "synth" : osd_learn_category(scene);
      std::map<std::uint16_t, std::vector<std::string>> object_categories;
      std::optional<synth::Scene> synth_scene;  // the frame's scene, built once
      if (synth_rec) synth_scene = synth_rec->sequence().at(static_cast<int>(idx));
      const LabelImage truth = synth_scene
                                   ? synth_truth(*f->labels(), *synth_scene, object_categories)
                                   : *f->labels();
      const RgbImage rgb = f->rgb() ? *f->rgb() : RgbImage{};
      nlohmann::json jf;
      if (recs.size() > 1) jf["source"] = rec.info().location;
      jf["scene"] = scene;
      jf["category"] = cat;
      if (synth_scene) {
        // The support links of the scored objects, in the scorer's object numbers (id + 1).
        nlohmann::json links = nlohmann::json::array();
        for (const synth::SupportLink& l : synth_scene->active_links()) {
          links.push_back({{"supported", l.supported + 1},
                           {"supporter", l.supporter + 1},
                           {"type", std::string(synth::to_string(l.type))}});
        }
        jf["links"] = links;
      }
      for (const std::string& m : methods) {
        const double t0 = now_ms();
        LabelImage labels;
        DepthImage depth;  // ours only: the filled depth, for each object's mean depth
        if (m == "unstack") {
          Segmentation seg = segmenter.segment(*f);
          labels = std::move(seg.labels);
          depth = std::move(seg.depth);
        } else {
          // The peers get the raw registered depth as an organised cloud, as PCL users would.
          const DepthStageResult raw = raw_stage.process(*f);
          labels = m == "pcl-planes-occ" ? pcl_planes_connected_components(raw.cloud, rgb)
                                         : pcl_supervoxel_lccp(raw.cloud, rgb);
        }
        const double dt = now_ms() - t0;
        time_ms[m] += dt;
        const auto s = score_osd_objects(truth, labels);
        for (const ObjectScore& os : s) {
          if (synth_rec) {
            for (const std::string& c : object_categories[os.object]) scores[m][c].push_back(os);
          } else {
            scores[m][cat].push_back(os);
          }
          scores[m]["overall"].push_back(os);
        }
        const ScoreSummary sum = summarise(s);
        jf[m] = {{"mean_iou", sum.mean_iou}, {"objects", sum.objects}, {"iou50", sum.iou50},
                 {"over", sum.over},         {"under", sum.under},     {"ms", dt}};
        jf[m]["per_object"] = per_object_json(s, truth, depth, object_categories);
      }
      per_frame.push_back(jf);
    }
  }
  progress.finish();
  nlohmann::json j;
  j["source"] = locations.size() == 1 ? locations[0] : nlohmann::json(locations);
  if (locations.size() > 1) j["sources"] = locations;
  j["frames"] = per_frame.size();
  j["depth_filter"] = o.filter;
  std::printf("%-20s %-10s %7s %8s %7s %7s %7s %7s %9s\n", "method", "category", "objects",
              "meanIoU", "IoU>=.5", "IoU>=.8", "over", "under", "ms/frame");
  for (const std::string& m : methods) {
    for (const std::string cat :
         {"boxes", "stacked", "occluded", "cylinders", "other", "box", "book", "can", "bowl",
          "tray", "plate", "overall"}) {
      const auto it = scores[m].find(cat);
      if (it == scores[m].end()) continue;
      const ScoreSummary s = summarise(it->second);
      const double ms =
          per_frame.empty() ? 0.0 : time_ms[m] / static_cast<double>(per_frame.size());
      std::printf("%-20s %-10s %7zu %8.3f %7.3f %7.3f %7.3f %7.3f %9.1f\n", m.c_str(), cat.c_str(),
                  s.objects, s.mean_iou, s.iou50, s.iou80, s.over, s.under,
                  cat == "overall" ? ms : 0.0);
      j["summary"][m][cat] = {{"objects", s.objects}, {"mean_iou", s.mean_iou}, {"iou50", s.iou50},
                              {"iou80", s.iou80},     {"over", s.over},         {"under", s.under}};
    }
    j["summary"][m]["ms_per_frame"] =
        per_frame.empty() ? 0.0 : time_ms[m] / static_cast<double>(per_frame.size());
  }
  j["per_frame"] = per_frame;
  if (!o.json.empty()) write_json_file(o.json, j);
  return 0;
}

// Registered by hand: the command's name has a hyphen, which UNSTACK_COMMAND cannot spell.
const bool eval_segment_registered = register_command(
    {"eval-segment", "Score segmentation (ours and PCL's) against instance labels",
     [](CLI::App& app) {
       auto o = std::make_shared<EvalOptions>();
       app.add_option("sources", o->sources,
                      "Labelled recordings (OSD .pcd folder or file, synth:SEED...), one or more: "
                      "the figures are pooled over all of them");
       app.add_option("--calibration", o->calibration,
                      "Calibration YAML replacing the sources' own (config/calibration/*.yaml)")
           ->check(CLI::ExistingFile);
       app.add_option("--synth-test", o->synth_test,
                      "Also the first N seeds of the synthetic test split (synth:9, 19, 29, ...)")
           ->check(CLI::NonNegativeNumber);
       app.add_option("--frames", o->frames, "Frame indices to score in every source (default: all)");
       app.add_flag("--pcl,!--no-pcl", o->pcl, "Also run PCL's pipelines (default on)");
       app.add_option("--json", o->json, "Write the figures as JSON to this file");
       app.add_option("--depth-filter", o->filter,
                      "Depth stage filter: none, box, joint-bilateral, guided, fgs, domain-transform (default)");
       app.add_option("--set", o->set, "NAME=VALUE segmenter parameter override (repeatable)");
       app.add_option("--edge-model", o->edge_model,
                      "Learned edge veto (default config/models/edges.yml.gz, or "
                      "$UNSTACK_MODELS/edges.yml.gz; none: the rules alone)");
       app.add_option("--region-model", o->region_model,
                      "Learned region merge (default config/models/regions.yml.gz, or "
                      "$UNSTACK_MODELS/regions.yml.gz; none: no merge)");
       return [o] { return run_eval(*o); };
     }});

}  // namespace
}  // namespace unstack::cli
