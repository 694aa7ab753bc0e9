#include "cli/common.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>

#include "cli/command.hpp"
#include "unstack/core/calibration.hpp"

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

Progress::Progress(std::string what, std::size_t total)
    : what_(std::move(what)), total_(total), start_(now_s()), tty_(stderr_is_terminal()) {}

void Progress::update(std::size_t done) {
  if (!tty_) return;
  const double t = now_s();
  if (t - last_draw_ < 0.1 && done < total_) return;
  last_draw_ = t;
  const double elapsed = t - start_;
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double left = rate > 0 && total_ > done ? static_cast<double>(total_ - done) / rate : 0.0;
  const int width = 30;
  const int filled = total_ ? static_cast<int>(width * static_cast<double>(done) / static_cast<double>(total_)) : 0;
  std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu %.1f/s %.0fs left ", what_.c_str(), filled,
               "##############################", width - filled, "", done, total_, rate, left);
  std::fflush(stderr);
}

void Progress::finish() {
  if (tty_) std::fprintf(stderr, "\n");
}

}  // namespace unstack::cli
