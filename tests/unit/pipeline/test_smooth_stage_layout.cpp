// Regression (found under ASan, session 4): SmoothStage's member was an unqualified `DepthStage`,
// which named unstack::pipeline::DepthStage (registration) in a file that had included
// unstack/pipeline/depth_stage.hpp first and unstack::DepthStage (smoothing) elsewhere. Its
// constructor (perception_stages.cpp) then built one layout and a destructor inlined in such a
// file destroyed the other: "attempting free on address which was not malloc()-ed" at the end of
// every `unstack replay` / `unstack live` with the full pipeline. This file includes the
// registration stage first on purpose; constructing, moving and destroying a SmoothStage here
// (constructor in the library, destructor here) must be clean under ASan.
#include "unstack/pipeline/depth_stage.hpp"  // first: the include order that broke it
#include "unstack/pipeline/perception_stages.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "unstack/core/calibration.hpp"

namespace unstack::pipeline {
namespace {

TEST(SmoothStage, OneLayoutWhateverTheIncludeOrder) {
  Calibration calib = Calibration::nyu_default();
  // A name longer than the small-string buffer: a wrong layout frees a wild pointer.
  calib.name = "a calibration name longer than fifteen characters";
  {
    SmoothStage a(calib);
    SmoothStage b(std::move(a));
    EXPECT_EQ(b.name(), "smooth");
  }
  auto p = std::make_shared<SmoothStage>(calib);
  EXPECT_EQ(p->name(), "smooth");
  p.reset();
}

}  // namespace
}  // namespace unstack::pipeline
