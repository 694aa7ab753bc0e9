#include "unstack/core/error.hpp"
#include "unstack/io/pnm.hpp"
#include "unstack/io/recordings.hpp"

namespace unstack {

namespace {

class NyuPair final : public IndexedRecording {
 public:
  NyuPair(std::filesystem::path depth, std::filesystem::path color,
          const std::optional<Calibration>& calibration)
      : depth_(std::move(depth)), color_(std::move(color)) {
    for (const auto& p : {depth_, color_}) {
      if (!std::filesystem::is_regular_file(p)) throw InputError(p.string(), "missing");
    }
    info_.kind = "nyu";
    info_.has_timing = false;
    info_.location = depth_.string() + "," + color_.string();
    info_.calibration = calibration.value_or(Calibration::nyu_default());
    times_ = {0.0};
  }
  [[nodiscard]] Frame read(std::size_t index) const override {
    const auto& c = info_.calibration;
    FrameData f;
    f.origin = {"nyu", depth_.string(), color_.string(), static_cast<std::int64_t>(index)};
    try {
      f.raw_disparity = pnm::read_p5_u16le(depth_.string(), c.depth.width, c.depth.height);
      f.rgb = pnm::read_p6(color_.string(), c.rgb.width, c.rgb.height);
    } catch (const InputError& e) {
      throw FrameError(e, static_cast<std::int64_t>(index));
    }
    return Frame(std::move(f));
  }

 private:
  std::filesystem::path depth_, color_;
};

}  // namespace

std::unique_ptr<Recording> open_nyu_pair(const std::filesystem::path& depth_pgm,
                                         const std::filesystem::path& color_ppm,
                                         const std::optional<Calibration>& calibration) {
  return std::make_unique<NyuPair>(depth_pgm, color_ppm, calibration);
}

}  // namespace unstack
