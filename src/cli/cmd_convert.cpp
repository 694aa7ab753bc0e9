// unstack convert SOURCE --to DIR: any recording to a fakenect dump.
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/replay.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;

struct ConvertOptions {
  SourceOptions source;
  std::string to;
  bool strict = false;
};

int run_convert(const ConvertOptions& o) {
  install_interrupt_handlers();
  const fs::path out(o.to);
  if (fs::exists(out) && !(fs::is_directory(out) && fs::is_empty(out))) {
    throw InputError(o.to, "exists and is not an empty folder: refusing to overwrite");
  }
  auto rec = open_source(o.source);
  for (const auto& p : rec->info().problems) std::cerr << "unstack: warning: " << p << "\n";

  // Write beside the destination and rename at the end: DIR is complete or absent.
  const fs::path partial = out.string() + ".partial-" + std::to_string(getpid());
  std::optional<FakenectWriter> writer;
  Progress progress("convert", rec->size());
  ReplayOptions ro;  // as fast as possible, once through
  ro.strict = o.strict;
  Replayer frames(*rec, ro);
  frames.on_problem([](const FrameError& e) {
    std::cerr << "unstack: skipped corrupt frame: " << e.what() << "\n";
  });
  try {
    std::size_t done = 0;
    while (!interrupted()) {
      const std::optional<Frame> f = frames.next();
      if (!f) break;
      progress.update(++done);
      if (!writer) {
        // Depth that is already registered keeps its grid: the dump's calibration says so.
        Calibration c = rec->info().calibration;
        if (!f->raw_disparity() && f->metric_depth() && f->metric_depth_grid() == Grid::kRgbCamera) {
          const DisparityModel model = c.disparity;
          c = Calibration::registered(c.rgb, c.name + "-registered");
          c.disparity = model;
        }
        writer.emplace(partial, c);
      }
      writer->write(*f);
    }
    progress.finish();
    if (!writer) throw InputError(o.source.source, "no frame could be read: nothing written");
    writer->finish();
  } catch (...) {
    writer.reset();
    std::error_code ec;
    fs::remove_all(partial, ec);
    throw;
  }
  const std::size_t written = writer->frames_written();
  writer.reset();
  if (interrupted()) {
    std::cerr << "unstack: interrupted: " << written << " frames kept in " << partial << "\n";
    return static_cast<int>(ExitCode::kInterrupted);
  }
  if (fs::exists(out)) fs::remove(out);  // the empty folder checked above
  fs::rename(partial, out);
  std::cout << "wrote " << written << " frames to " << out.string();
  if (const auto corrupt = frames.stats().corrupt) {
    std::cout << " (" << corrupt << " corrupt frames skipped)";
  }
  std::cout << "\n";
  return 0;
}

}  // namespace

UNSTACK_COMMAND(convert, "Convert a recording into a fakenect dump (playable by Debian's fakenect)",
                [](CLI::App& app) {
                  auto o = std::make_shared<ConvertOptions>();
                  add_source_options(app, o->source);
                  app.add_option("--to", o->to, "Output folder (must not exist, or be empty)")->required();
                  app.add_flag("--strict", o->strict, "A corrupt frame is fatal (exit 3), not skipped");
                  return [o] { return run_convert(*o); };
                });

}  // namespace unstack::cli
