#include "cli/common.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "cli/command.hpp"
#include "unstack/core/calibration.hpp"
#include "unstack/segment/edge_model.hpp"

namespace unstack::cli {

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void on_signal(int) { g_interrupted.store(true); }
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void add_source_options(CLI::App& app, SourceOptions& o) {
  app.add_option("source", o.source,
                 "Recording: a fakenect/NYU dump folder, a TUM folder, a .pcd file or folder, an NYU "
                 "or TUM pair folder, or a spec such as synth:SEED (docs/FORMATS.md)")
      ->required();
  app.add_option("--calibration", o.calibration,
                 "Calibration YAML replacing the source's own (config/calibration/*.yaml)")
      ->check(CLI::ExistingFile);
}

std::shared_ptr<const EdgeModel> edge_model_option(const std::string& value,
                                                   const std::string& models_dir) {
  if (value == "none") return nullptr;
  if (value.empty()) return load_edge_model(models_dir);
  return EdgeModel::load(value);
}

std::shared_ptr<const RegionModel> region_model_option(const std::string& value,
                                                       const std::string& models_dir) {
  if (value == "none") return nullptr;
  if (value.empty()) return load_region_model(models_dir);
  return RegionModel::load(value);
}

void set_segmenter_models(SegmenterConfig& config, const std::string& models_dir,
                          const std::string& edge_value, const std::string& region_value) {
  config.edge_model = edge_model_option(edge_value, models_dir);
  config.region_model = region_model_option(region_value, models_dir);
}

std::unique_ptr<Recording> open_source(const SourceOptions& o) {
  std::optional<Calibration> calib;
  if (!o.calibration.empty()) calib = load_calibration(o.calibration);
  return open_recording(o.source, calib);
}

void install_interrupt_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool interrupted() { return g_interrupted.load(); }

namespace {

std::string clock_text(double s) {
  char buf[32];
  const long t = s < 0 ? 0 : static_cast<long>(s + 0.5);
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  }
  return buf;
}

int terminal_columns() {
  winsize ws{};
  if (ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) return ws.ws_col;
  return 80;
}

}  // namespace

Progress::Progress(std::string what, std::size_t total)
    : what_(std::move(what)), total_(total), start_(now_s()), tty_(stderr_is_terminal()) {
  const char* env = std::getenv("UNSTACK_PROGRESS");
  const std::string mode = env ? env : "";
  if (mode == "off") {
    mode_ = Mode::kQuiet;
  } else if (mode == "lines") {
    mode_ = Mode::kLines;
  } else if (mode == "bar" || tty_) {
    mode_ = Mode::kBar;
  }
}

std::string Progress::format_bar(const std::string& what, std::size_t done, std::size_t total,
                                 double elapsed_s, int columns) {
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  char tail[96];
  if (total > 0) {
    const std::string left =
        rate > 0 ? clock_text(static_cast<double>(total > done ? total - done : 0) / rate) : "?";
    std::snprintf(tail, sizeof tail, " %zu/%zu %.1f/s %s left", done, total, rate, left.c_str());
  } else {
    std::snprintf(tail, sizeof tail, " %zu %.1f/s %s", done, rate, clock_text(elapsed_s).c_str());
  }
  std::string line = what;
  if (total > 0) {
    const int room = columns - 1 - static_cast<int>(what.size() + std::strlen(tail)) - 3;
    const int width = std::clamp(room, 0, 40);
    if (width >= 5) {
      const double share = std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
      const int filled = static_cast<int>(width * share);
      line += " [" + std::string(static_cast<std::size_t>(filled), '#') +
              std::string(static_cast<std::size_t>(width - filled), '.') + "]";
    }
  }
  line += tail;
  if (static_cast<int>(line.size()) > columns - 1) line.resize(static_cast<std::size_t>(std::max(0, columns - 1)));
  return line;
}

void Progress::update(std::size_t done) {
  done_ = done;
  if (mode_ != Mode::kBar) return;
  const double t = now_s();
  if (t - last_draw_ < 0.1 && (total_ == 0 || done < total_)) return;
  last_draw_ = t;
  const std::string line = format_bar(what_, done, total_, t - start_, terminal_columns());
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (mode_ == Mode::kQuiet) return;
  const double elapsed = now_s() - start_;
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  std::fprintf(stderr, "%s%s: %zu done in %s (%.1f/s)\n", mode_ == Mode::kBar ? "\r\033[K" : "",
               what_.c_str(), done_, clock_text(elapsed).c_str(), rate);
  std::fflush(stderr);
}

}  // namespace unstack::cli
