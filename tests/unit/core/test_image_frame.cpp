#include <gtest/gtest.h>

#include "unstack/core/frame.hpp"

namespace unstack {
namespace {

// An image refuses pixels that do not match its size.
TEST(Image, RejectsPixelCountMismatch) {
  EXPECT_THROW(Image<float>(4, 3, std::vector<float>(11)), std::invalid_argument);
  EXPECT_NO_THROW(Image<float>(4, 3, std::vector<float>(12)));
}

// Copies share pixels and compare equal; a changed pixel makes them differ.
TEST(Image, CopiesShareAndCompareByPixels) {
  const auto a = Image<int>::filled(3, 2, 7);
  const Image<int> b = a;
  EXPECT_EQ(a.data(), b.data());
  EXPECT_EQ(a, b);
  auto px = a.copy_pixels();
  px[4] = 8;
  const Image<int> c(3, 2, std::move(px));
  EXPECT_NE(a, c);
  EXPECT_EQ(c.at(1, 1), 8);
  EXPECT_EQ(a.at(1, 1), 7);
}

// A frame is a value: copies share its data and nothing can change it.
TEST(Frame, IsAnImmutableSharedValue) {
  FrameData d;
  d.sequence = 5;
  d.host_time = 12.5;
  d.rgb = RgbImage::filled(2, 2, Rgb8{1, 2, 3});
  const Frame f(d);
  const Frame g = f;
  EXPECT_EQ(&f.data(), &g.data());
  EXPECT_EQ(g.sequence(), 5u);
  EXPECT_DOUBLE_EQ(g.host_time(), 12.5);
  EXPECT_FALSE(g.raw_disparity().has_value());
  EXPECT_EQ(g.rgb()->at(1, 1), (Rgb8{1, 2, 3}));
  static_assert(std::is_same_v<decltype(f.rgb()), const std::optional<RgbImage>&>);
}

}  // namespace
}  // namespace unstack
