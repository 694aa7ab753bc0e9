// Detection precision and recall over the synthetic test split (docs/TARGET.md), and the tool that
// writes the committed templates of config/templates/.
//
//   target_eval [--first 9] [--count 20] [--azimuth 0.15] [--distance 0.6] [--min-visible 1500]
//     Seeds first, first + 10, ... (first % 10 == 9: the test split), mixed scenes, frame 0.
//     Present cases: every graspable object with at least --min-visible visible pixels, template =
//     that object rendered alone (tests/unit/target/synth_templates.hpp). Absent cases: the same
//     scene with the template of an object of the next evaluated seed (never in this scene).
//     A present case is a true positive when found and at least half the inliers lie on the
//     object's ground-truth pixels; any other detection is a false positive.
//   target_eval --sequences [--first 9] [--count 5] [--retry 3]
//     Tracking over synth:SEED:sequence:30 (a removal, an addition, a move, a hand, camera jitter):
//     targets are the graspables with at least 3000 visible pixels at frame 0 (template as above),
//     our segmenter runs on every frame. A frame where at least half of the target's frame-0
//     pixels are seen is correct when the target is found or tracked with at least half of its
//     pixels on the object; a frame where less than a tenth is seen is correct when it is lost.
//   target_eval --write-templates DIR SEED OBJECT...   synth:SEED:sequence objects as DIR/synth-SEED-OBJECT.png
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "unit/target/synth_templates.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/target/detector.hpp"
#include "unstack/target/tracker.hpp"

using namespace unstack;

namespace {

double iou(const LabelImage& gt, int id, const LabelImage& seg, const std::vector<std::uint16_t>& ids) {
  std::size_t i = 0, u = 0;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    const bool a = gt.data()[k] == id;
    const bool b = std::find(ids.begin(), ids.end(), seg.data()[k]) != ids.end();
    i += a && b;
    u += a || b;
  }
  return u ? static_cast<double>(i) / static_cast<double>(u) : 0.0;
}

}  // namespace

int run_sequences(std::uint64_t first, int count, int retry, double azimuth, double distance,
                  const target::DetectorConfig& dc) {
  const Segmenter segmenter(Calibration::nyu_default());
  int scored = 0, correct = 0, frames = 0, sift = 0, targets = 0;
  int vis_scored = 0, vis_correct = 0, hid_scored = 0, hid_correct = 0;
  std::vector<double> track_ms, sift_ms;
  for (int k = 0; k < count; ++k) {
    const std::uint64_t seed = first + 10 * static_cast<std::uint64_t>(k);
    const synth::SynthRecording rec({seed, synth::SceneKind::kSequence, 30});
    std::vector<Frame> fr;
    std::vector<Segmentation> segs;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      fr.push_back(rec.frame(i));
      segs.push_back(segmenter.segment(fr.back()));
    }
    const auto& scene = rec.sequence().scene;
    std::vector<std::size_t> vis0(scene.objects.size() + 1, 0);
    for (auto l : fr[0].labels()->pixels()) if (l < vis0.size()) ++vis0[l];
    for (const auto& o : scene.objects) {
      if (o.structure != synth::StructureClass::kGraspable || vis0[static_cast<std::size_t>(o.id)] < 3000) continue;
      const auto t = testing::studio_template(o, scene.T_WD, azimuth, distance);
      std::optional<target::Template> templ;
      try {
        templ = target::Template::from_image(t.rgb, t.mask, "t", dc);
      } catch (const target::TemplateError&) {
        continue;
      }
      ++targets;
      target::TrackerConfig cfg;
      cfg.detector = dc;
      cfg.lost_retry_frames = retry;
      target::TargetTracker tracker(target::parse_target("template:t"), *templ, cfg);
      std::string states;
      for (std::size_t i = 0; i < fr.size(); ++i) {
        const auto st = tracker.update(fr[i], segs[i]);
        ++frames;
        if (st.sift_ran) {
          ++sift;
          sift_ms.push_back(st.ms);
        } else if (st.status == target::TrackStatus::kTracked) {
          track_ms.push_back(st.ms);
        }
        std::size_t seen = 0, on = 0, all = 0;
        const auto& gt = *fr[i].labels();
        for (std::size_t p = 0; p < gt.size(); ++p) {
          const bool is_o = gt.data()[p] == o.id;
          seen += is_o;
          if (std::find(st.regions.begin(), st.regions.end(), segs[i].labels.data()[p]) != st.regions.end()) {
            ++all;
            on += is_o;
          }
        }
        const double v = static_cast<double>(seen) / static_cast<double>(vis0[static_cast<std::size_t>(o.id)]);
        char c = '.';
        if (v >= 0.5) {
          const bool ok = st.status != target::TrackStatus::kLost && 2 * on >= all && all > 0;
          ++scored;
          ++vis_scored;
          correct += ok;
          vis_correct += ok;
          c = ok ? (st.status == target::TrackStatus::kFound ? 'F' : 'T') : 'x';
        } else if (v < 0.1) {
          const bool ok = st.status == target::TrackStatus::kLost;
          ++scored;
          ++hid_scored;
          correct += ok;
          hid_correct += ok;
          c = ok ? 'L' : 'x';
        }
        states += c;
      }
      std::printf("seq %llu object %d (%s, %zu px): %s\n", static_cast<unsigned long long>(seed), o.id,
                  to_string(o.kind), vis0[static_cast<std::size_t>(o.id)], states.c_str());
      std::fflush(stdout);
    }
  }
  std::sort(track_ms.begin(), track_ms.end());
  std::sort(sift_ms.begin(), sift_ms.end());
  std::printf("\nsequences %d, targets %d, frames %d, retry %d: correct %.3f of %d scored frames "
              "(seen: %d/%d, hidden: %d/%d); SIFT on %.3f of frames (median %.1f ms), tracked "
              "median %.2f ms\n",
              count, targets, frames, retry, scored ? static_cast<double>(correct) / scored : 0.0, scored,
              vis_correct, vis_scored, hid_correct, hid_scored,
              frames ? static_cast<double>(sift) / frames : 0.0,
              sift_ms.empty() ? 0.0 : sift_ms[sift_ms.size() / 2],
              track_ms.empty() ? 0.0 : track_ms[track_ms.size() / 2]);
  return 0;
}

int main(int argc, char** argv) {
  std::uint64_t first = 9;
  int count = 20, min_visible = 1500;
  double azimuth = 0.15, distance = 0.6;
  target::DetectorConfig dc;
  bool sequences = false;
  int retry = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--write-templates") {
      const std::string dir = next();
      const std::uint64_t seed = std::stoull(next());
      const auto seq = synth::generate_sequence(seed, synth::SceneKind::kSequence, 30);
      for (++i; i < argc; ++i) {
        const int id = std::atoi(argv[i]);
        const auto t = testing::studio_template(seq.scene.object(id), seq.scene.T_WD, azimuth, distance);
        const std::string path = dir + "/synth-" + std::to_string(seed) + "-" + std::to_string(id) + ".png";
        if (t.rgb.empty() || !testing::write_rgba_png(t, path)) {
          std::fprintf(stderr, "cannot write %s\n", path.c_str());
          return 3;
        }
        std::printf("%s %dx%d\n", path.c_str(), t.rgb.width(), t.rgb.height());
      }
      return 0;
    }
    if (a == "--sequences") sequences = true;
    else if (a == "--retry") retry = std::stoi(next());
    else if (a == "--first") first = std::stoull(next());
    else if (a == "--count") count = std::stoi(next());
    else if (a == "--azimuth") azimuth = std::stod(next());
    else if (a == "--distance") distance = std::stod(next());
    else if (a == "--ratio") dc.ratio = std::stod(next());
    else if (a == "--contrast") dc.sift_contrast = std::stod(next());
    else if (a == "--min-inliers") dc.min_inliers = std::stoi(next());
    else if (a == "--min-visible") min_visible = std::stoi(next());
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (sequences) return run_sequences(first, count, retry, azimuth, distance, dc);
  const target::Detector detector(dc);
  const Segmenter segmenter(Calibration::nyu_default());
  int tp = 0, fp = 0, fn = 0, tn = 0, present = 0, absent = 0, featureless = 0;
  double iou_sum = 0, best_single_sum = 0, ms_sum = 0;
  int n_det = 0;
  std::vector<double> ms_all;
  for (int k = 0; k < count; ++k) {
    const std::uint64_t seed = first + 10 * static_cast<std::uint64_t>(k);
    const std::uint64_t other = first + 10 * static_cast<std::uint64_t>((k + 1) % count);
    const synth::SynthRecording rec({seed, synth::SceneKind::kMixed, 1});
    const synth::SynthRecording rec_other({other, synth::SceneKind::kMixed, 1});
    const Frame f = rec.frame(0);
    const Segmentation seg = segmenter.segment(f);
    const synth::Scene& scene = rec.sequence().scene;
    const LabelImage& gt = *f.labels();
    std::vector<std::size_t> visible(scene.objects.size() + 1, 0);
    for (auto l : gt.pixels()) if (l < visible.size()) ++visible[l];
    // Absent objects: the other scene's graspables, in turn.
    std::vector<int> other_ids;
    for (const auto& o : rec_other.sequence().scene.objects) {
      if (o.structure == synth::StructureClass::kGraspable) other_ids.push_back(o.id);
    }
    std::size_t next_other = 0;
    for (const auto& o : scene.objects) {
      if (o.structure != synth::StructureClass::kGraspable) continue;
      if (visible[static_cast<std::size_t>(o.id)] < static_cast<std::size_t>(min_visible)) continue;
      for (int pass = 0; pass < 2; ++pass) {
        const bool is_present = pass == 0;
        if (!is_present && other_ids.empty()) continue;
        const synth::SceneObject& src =
            is_present ? o : rec_other.sequence().scene.object(other_ids[next_other++ % other_ids.size()]);
        const auto& view = is_present ? scene.T_WD : rec_other.sequence().scene.T_WD;
        const auto t = testing::studio_template(src, view, azimuth, distance);
        std::optional<target::Template> templ;
        try {
          templ = target::Template::from_image(t.rgb, t.mask, "t", dc);
        } catch (const target::TemplateError& e) {
          ++featureless;
          std::printf("seed %llu object %d %s: featureless template (%s)\n",
                      static_cast<unsigned long long>(seed), src.id, is_present ? "present" : "absent",
                      to_string(src.kind));
          continue;
        }
        const auto t0 = std::chrono::steady_clock::now();
        const auto d = detector.detect(*templ, *f.rgb(), seg);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        ms_sum += ms;
        ms_all.push_back(ms);
        ++n_det;
        bool correct = false;
        if (d.found && is_present) {
          int on = 0;
          for (const auto& p : d.inlier_points) {
            const int x = static_cast<int>(p[0] + 0.5f), y = static_cast<int>(p[1] + 0.5f);
            on += gt.contains(x, y) && gt.at(x, y) == o.id;
          }
          correct = 2 * on >= static_cast<int>(d.inlier_points.size());
        }
        double j = 0, best = 0;
        if (is_present) {
          ++present;
          if (correct) {
            ++tp;
            j = iou(gt, o.id, seg.labels, d.regions);
            iou_sum += j;
            for (auto id : d.regions) best = std::max(best, iou(gt, o.id, seg.labels, {id}));
            best_single_sum += best;
          } else {
            ++fn;
            if (d.found) ++fp;
          }
        } else {
          ++absent;
          if (d.found) ++fp; else ++tn;
        }
        std::printf("seed %llu object %d (%s, %zu px) %s: %s %s inliers %d/%d regions %zu iou %.2f (best single %.2f) %.0f ms%s%s\n",
                    static_cast<unsigned long long>(seed), src.id, to_string(src.kind),
                    is_present ? visible[static_cast<std::size_t>(o.id)] : 0, is_present ? "present" : "absent",
                    d.found ? "found" : "not-found", d.model.c_str(), d.inliers, d.matches,
                    d.regions.size(), j, best, ms, d.found && is_present && !correct ? " WRONG PLACE" : "",
                    d.found ? "" : (" (" + d.why + ")").c_str());
        std::fflush(stdout);
      }
    }
  }
  std::sort(ms_all.begin(), ms_all.end());
  const double precision = tp + fp ? static_cast<double>(tp) / (tp + fp) : 0.0;
  const double recall = present ? static_cast<double>(tp) / present : 0.0;
  std::printf("\nseeds %llu..%llu step 10 (%d scenes), present %d, absent %d, featureless templates %d\n",
              static_cast<unsigned long long>(first),
              static_cast<unsigned long long>(first + 10 * static_cast<std::uint64_t>(count - 1)), count,
              present, absent, featureless);
  std::printf("TP %d FP %d FN %d TN %d  precision %.3f recall %.3f  absent rejected %.3f\n", tp, fp, fn, tn,
              precision, recall, absent ? static_cast<double>(tn) / absent : 0.0);
  std::printf("merged-region IoU over TPs %.3f (best single region %.3f); detection median %.1f ms\n",
              tp ? iou_sum / tp : 0.0, tp ? best_single_sum / tp : 0.0,
              ms_all.empty() ? 0.0 : ms_all[ms_all.size() / 2]);
  return 0;
}
