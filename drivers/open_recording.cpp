#include <algorithm>
#include <filesystem>

#include "unstack/core/error.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/io/source.hpp"
#ifdef UNSTACK_HAVE_SYNTH
#include "unstack/synth/recording.hpp"
#endif

namespace unstack {

namespace fs = std::filesystem;

namespace {

/// Splits "A,B" (the part of `spec` after its scheme); the error names the whole spec.
std::pair<std::string, std::string> split_pair(const std::string& spec, const std::string& rest,
                                               const std::string& what) {
  const auto comma = rest.find(',');
  if (comma == std::string::npos) {
    throw InputError(spec, "expected " + what + " as two paths separated by a comma");
  }
  return {rest.substr(0, comma), rest.substr(comma + 1)};
}

bool has_ext(const fs::path& p, const char* ext) { return p.extension() == ext; }

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

std::unique_ptr<Recording> open_recording(const std::string& spec,
                                          const std::optional<Calibration>& calibration) {
  const auto colon = spec.find(':');
  if (colon != std::string::npos && colon > 1) {
    const std::string scheme = spec.substr(0, colon);
    const std::string rest = spec.substr(colon + 1);
    if (scheme == "fakenect") return std::make_unique<FakenectRecording>(rest, calibration);
    if (scheme == "tum") return open_tum_sequence(rest, calibration);
    if (scheme == "pcd") return open_pcd(rest, calibration);
    if (scheme == "nyu") {
      const auto [d, c] = split_pair(spec, rest, "nyu:DEPTH.pgm,COLOR.ppm");
      return open_nyu_pair(d, c, calibration);
    }
    if (scheme == "tum-pair") {
      const auto [d, c] = split_pair(spec, rest, "tum-pair:DEPTH.png,COLOR.png");
      return open_tum_pair(d, c, calibration);
    }
    if (scheme == "synth") {
#ifdef UNSTACK_HAVE_SYNTH
      return synth::open_synth(spec);
#else
      throw InputError(spec, "this build has no synthetic scene generator");
#endif
    }
    throw InputError(spec, "unknown source kind '" + scheme +
                               "' (fakenect, tum, pcd, nyu, tum-pair, synth)");
  }

  const fs::path p(spec);
  if (!fs::exists(p)) throw InputError(spec, "no such file or folder");
  if (fs::is_regular_file(p)) {
    if (has_ext(p, ".pcd")) return open_pcd(p, calibration);
    throw InputError(spec, "not a recognised recording file (a .pcd, or a folder)");
  }
  if (fs::exists(p / "INDEX.txt")) return std::make_unique<FakenectRecording>(p, calibration);
  if (fs::exists(p / "depth.txt") && fs::exists(p / "rgb.txt")) return open_tum_sequence(p, calibration);

  std::vector<fs::path> pcd, pgm, ppm, png;
  for (const auto& e : fs::directory_iterator(p)) {
    if (!e.is_regular_file()) continue;
    if (has_ext(e.path(), ".pcd")) pcd.push_back(e.path());
    if (has_ext(e.path(), ".pgm")) pgm.push_back(e.path());
    if (has_ext(e.path(), ".ppm")) ppm.push_back(e.path());
    if (has_ext(e.path(), ".png")) png.push_back(e.path());
  }
  if (!pcd.empty()) return open_pcd(p, calibration);
  if (pgm.size() == 1 && ppm.size() == 1) return open_nyu_pair(pgm[0], ppm[0], calibration);
  if (png.size() == 2) {
    const bool first_is_depth = lower(png[0].filename().string()).find("depth") != std::string::npos;
    const bool second_is_depth = lower(png[1].filename().string()).find("depth") != std::string::npos;
    if (first_is_depth != second_is_depth) {
      return first_is_depth ? open_tum_pair(png[0], png[1], calibration)
                            : open_tum_pair(png[1], png[0], calibration);
    }
  }
  throw InputError(spec,
                   "not a recording: no INDEX.txt (fakenect), rgb.txt + depth.txt (TUM), *.pcd, "
                   "one .pgm + one .ppm (NYU pair) or a depth + colour PNG pair (TUM pair)");
}

}  // namespace unstack
