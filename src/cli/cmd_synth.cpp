// unstack synth --seed N --count K --out DIR [--kind KIND] [--frames F]: synthetic scenes with
// exact ground truth, each written as a fakenect dump plus ground_truth.json (docs/SYNTH.md).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;

struct SynthOptions {
  std::uint64_t seed = 0;
  std::uint64_t count = 1;
  std::string out;
  std::string kind = "mixed";
  int frames = 0;  // 0 = the kind's default
};

int run_synth(const SynthOptions& o) {
  install_interrupt_handlers();
  const auto kind = synth::parse_scene_kind(o.kind);
  if (!kind)
    throw InputError(o.kind, "unknown kind (expected stack, side, contain, mixed, sequence)");
  const fs::path out(o.out);
  fs::create_directories(out);
  nlohmann::json manifest = nlohmann::json::array();
  std::size_t total_frames = 0;
  Progress progress("synth", static_cast<std::size_t>(o.count));
  for (std::uint64_t k = 0; k < o.count && !interrupted(); ++k) {
    progress.update(static_cast<std::size_t>(k));
    synth::SynthSpec spec;
    spec.seed = o.seed + k;
    spec.kind = *kind;
    spec.frames = o.frames > 0 ? o.frames : (*kind == synth::SceneKind::kSequence ? 30 : 1);
    const std::string name = std::string(synth::to_string(*kind)) + "-" + std::to_string(spec.seed);
    const fs::path dir = out / name;
    synth::SynthRecording rec(spec);
    {
      // The writer refuses a non-empty folder: nothing is overwritten.
      FakenectWriter writer(dir, rec.info().calibration);
      for (std::size_t i = 0; i < rec.size() && !interrupted(); ++i) writer.write(rec.frame(i));
      writer.finish();
    }
    std::vector<std::string> labels;
    for (std::size_t i = 0; i < rec.size(); ++i)
      labels.push_back("labels/" + std::to_string(i) + ".png");
    const fs::path gt = dir / "ground_truth.json";
    std::ofstream f(gt);
    f << synth::ground_truth_json(rec.sequence(), labels) << "\n";
    if (!f) throw InputError(gt.string(), "write failed");
    manifest.push_back({{"dir", name},
                        {"seed", spec.seed},
                        {"kind", o.kind},
                        {"frames", spec.frames},
                        {"split", synth::to_string(synth::split_of_seed(spec.seed))}});
    total_frames += rec.size();
    if (!stderr_is_terminal()) {
      std::cerr << "synth: " << (k + 1) << "/" << o.count << " " << name << " (" << rec.size()
                << " frames)\n";
    }
  }
  progress.finish();
  const fs::path mpath = out / ("manifest-" + o.kind + "-" + std::to_string(o.seed) + ".json");
  std::ofstream m(mpath);
  m << manifest.dump(1) << "\n";
  if (!m) throw InputError(mpath.string(), "write failed");
  std::cerr << "synth: wrote " << manifest.size() << " scenes, " << total_frames << " frames to "
            << out.string() << "\n";
  return interrupted() ? static_cast<int>(ExitCode::kInterrupted) : 0;
}

}  // namespace

UNSTACK_COMMAND(
    synth, "Generate synthetic Kinect scenes with exact support ground truth", [](CLI::App& app) {
      auto opts = std::make_shared<SynthOptions>();
      app.add_option("--seed", opts->seed, "First seed (scenes use seed .. seed+count-1)")
          ->required();
      app.add_option("--count", opts->count, "Number of scenes")->check(CLI::Range(1, 1000000));
      app.add_option("--out", opts->out, "Output folder (one dump per scene inside)")->required();
      app.add_option("--kind", opts->kind, "stack, side, contain, mixed or sequence")
          ->check(CLI::IsMember({"stack", "side", "contain", "mixed", "sequence"}));
      app.add_option("--frames", opts->frames, "Frames per scene (default 1; 30 for sequence)")
          ->check(CLI::Range(1, 100000));
      return [opts] { return run_synth(*opts); };
    });

}  // namespace unstack::cli
