// The colorization reference fill (unstack/depth/colorization.hpp): holes in a plane are filled to
// the plane, a hole across a colour edge takes each side's depth, valid pixels are kept exactly,
// degenerate inputs are rejected or give an empty fill, and the two solvers agree.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <tuple>

#include "unstack/depth/colorization.hpp"

namespace unstack {
namespace {

constexpr int kW = 160;
constexpr int kH = 120;

std::size_t idx(int x, int y) { return static_cast<std::size_t>(y * kW + x); }

/// A tilted plane in depth, constant grey.
void plane(std::vector<float>& depth, std::vector<Rgb8>& rgb) {
  depth.assign(kW * kH, 0.0f);
  rgb.assign(kW * kH, Rgb8{128, 128, 128});
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) depth[idx(x, y)] = 1.0f + 0.002f * x + 0.001f * y;
  }
}

/// Left half red at 1.0 m, right half blue at 1.3 m, a little seeded texture in the grey.
void step(std::vector<float>& depth, std::vector<Rgb8>& rgb) {
  depth.assign(kW * kH, 0.0f);
  rgb.assign(kW * kH, Rgb8{});
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> jitter(-3, 3);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const bool left = x < kW / 2;
      depth[idx(x, y)] = left ? 1.0f : 1.3f;
      const auto j = static_cast<std::uint8_t>(60 + jitter(rng));
      rgb[idx(x, y)] = left ? Rgb8{200, j, j} : Rgb8{j, j, 200};
    }
  }
}

using Param = std::tuple<ColorizationSystem, ColorizationSolver>;
class Colorization : public ::testing::TestWithParam<Param> {
 protected:
  [[nodiscard]] ColorizationConfig config() const {
    ColorizationConfig c;
    c.system = std::get<0>(GetParam());
    c.solver = std::get<1>(GetParam());
    return c;
  }
};

TEST_P(Colorization, FillsAHoleInAPlaneToThePlane) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  plane(depth, rgb);
  const std::vector<float> truth = depth;
  for (int y = 40; y < 70; ++y) {
    for (int x = 50; x < 90; ++x) depth[idx(x, y)] = 0.0f;
  }
  ColorizationConfig c = config();
  c.cg_tolerance = 1e-10;
  ColorizationStats st;
  const DepthImage out =
      colorization_fill(DepthImage(kW, kH, depth), RgbImage(kW, kH, rgb), c, &st);
  EXPECT_EQ(st.unknowns, 30u * 40u);
  for (int y = 40; y < 70; ++y) {
    for (int x = 50; x < 90; ++x) {
      ASSERT_NEAR(out.at(x, y), truth[idx(x, y)], 1e-4) << x << "," << y;
    }
  }
}

TEST_P(Colorization, AHoleAtAColourEdgeTakesTheDepthOfItsOwnSide) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  step(depth, rgb);
  for (int y = 50; y < 70; ++y) {
    for (int x = kW / 2 - 10; x < kW / 2 + 10; ++x) depth[idx(x, y)] = 0.0f;
  }
  const ColorizationConfig c = config();
  const DepthImage out = colorization_fill(DepthImage(kW, kH, depth), RgbImage(kW, kH, rgb), c);
  for (int y = 50; y < 70; ++y) {
    for (int x = kW / 2 - 10; x < kW / 2 + 10; ++x) {
      const float want = x < kW / 2 ? 1.0f : 1.3f;
      ASSERT_NEAR(out.at(x, y), want, 0.01) << x << "," << y;
    }
  }
}

TEST_P(Colorization, KeepsValidPixelsExactlyAndFillsEveryHole) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  step(depth, rgb);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> noise(-0.004f, 0.004f);
  std::bernoulli_distribution hole(0.2);
  for (float& z : depth) z = hole(rng) ? 0.0f : z + noise(rng);
  const ColorizationConfig c = config();
  const DepthImage in(kW, kH, depth);
  const DepthImage out = colorization_fill(in, RgbImage(kW, kH, rgb), c);
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in.data()[i] > 0) {
      ASSERT_EQ(out.data()[i], in.data()[i]) << i;
    } else {
      ASSERT_GT(out.data()[i], 0.9f) << i;
      ASSERT_LT(out.data()[i], 1.4f) << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    SystemsAndSolvers, Colorization,
    ::testing::Combine(::testing::Values(ColorizationSystem::kToolbox, ColorizationSystem::kEnergy),
                       ::testing::Values(ColorizationSolver::kConjugateGradient,
                                         ColorizationSolver::kSimplicialLdlt)),
    [](const auto& info) {
      return to_string(std::get<0>(info.param)) + "_" + to_string(std::get<1>(info.param));
    });

// The toolbox system: with a uniform grey image every weight is 1/8, so every filled pixel is the
// mean of its 8 neighbours (what fill_depth_colorization.m solves). Levin's energy is not.
TEST(ColorizationToolbox, EveryHoleIsTheWeightedMeanOfItsNeighbours) {
  std::vector<float> depth(kW * kH);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> z(0.8f, 2.5f);
  std::bernoulli_distribution hole(0.3);
  for (float& v : depth) v = z(rng);
  for (int y = 1; y < kH - 1; ++y) {
    for (int x = 1; x < kW - 1; ++x) {
      if (hole(rng)) depth[idx(x, y)] = 0.0f;
    }
  }
  const RgbImage grey = RgbImage::filled(kW, kH, Rgb8{90, 90, 90});
  const DepthImage in(kW, kH, depth);
  double worst_toolbox = 0, worst_energy = 0;
  for (ColorizationSystem sys : {ColorizationSystem::kToolbox, ColorizationSystem::kEnergy}) {
    ColorizationConfig c;
    c.system = sys;
    const DepthImage out = colorization_fill(in, grey, c);
    for (int y = 1; y < kH - 1; ++y) {
      for (int x = 1; x < kW - 1; ++x) {
        if (in.at(x, y) > 0) continue;
        double mean = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx || dy) mean += out.at(x + dx, y + dy) / 8.0;
          }
        }
        double& worst = sys == ColorizationSystem::kToolbox ? worst_toolbox : worst_energy;
        worst = std::max(worst, std::abs(out.at(x, y) - mean));
      }
    }
  }
  EXPECT_LT(worst_toolbox, 1e-4);
  EXPECT_GT(worst_energy, 1e-2);
}

TEST(ColorizationSolvers, AgreeOnTheSameHoles) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  step(depth, rgb);
  for (int y = 20; y < 100; y += 7) {
    for (int x = 10; x < 150; ++x) depth[idx(x, y)] = 0.0f;
  }
  ColorizationConfig cg;
  cg.solver = ColorizationSolver::kConjugateGradient;
  cg.cg_tolerance = 1e-10;
  ColorizationStats st;
  const DepthImage a = colorization_fill(DepthImage(kW, kH, depth), RgbImage(kW, kH, rgb), cg, &st);
  EXPECT_LE(st.residual, 1e-10);
  EXPECT_GT(st.unknowns, 0u);
  ColorizationConfig ld;
  ld.solver = ColorizationSolver::kSimplicialLdlt;
  const DepthImage b = colorization_fill(DepthImage(kW, kH, depth), RgbImage(kW, kH, rgb), ld);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a.data()[i], b.data()[i], 1e-4) << i;
}

TEST(ColorizationInputs, AllInvalidGivesAllZero) {
  const DepthImage in = DepthImage::filled(kW, kH, 0.0f);
  const DepthImage out = colorization_fill(in, RgbImage::filled(kW, kH, Rgb8{10, 20, 30}));
  ASSERT_EQ(out.width(), kW);
  for (float z : out.pixels()) ASSERT_EQ(z, 0.0f);
}

TEST(ColorizationInputs, NothingToFillReturnsTheInput) {
  const DepthImage in = DepthImage::filled(kW, kH, 2.0f);
  ColorizationStats st;
  const DepthImage out = colorization_fill(in, RgbImage::filled(kW, kH, Rgb8{}), {}, &st);
  EXPECT_EQ(st.unknowns, 0u);
  EXPECT_TRUE(out == in);
}

TEST(ColorizationInputs, EmptyAndMismatchedSizesAreRejected) {
  EXPECT_THROW((void)colorization_fill(DepthImage{}, RgbImage{}), std::invalid_argument);
  EXPECT_THROW((void)colorization_fill(DepthImage::filled(kW, kH, 1.0f),
                                       RgbImage::filled(kW, kH - 1, Rgb8{})),
               std::invalid_argument);
  EXPECT_THROW((void)colorization_fill(DepthImage::filled(kW, kH, 1.0f), RgbImage{}),
               std::invalid_argument);
  EXPECT_THROW((void)parse_colorization_solver("lu"), std::invalid_argument);
  EXPECT_THROW((void)parse_colorization_system("nyu"), std::invalid_argument);
  EXPECT_EQ(parse_colorization_system("energy"), ColorizationSystem::kEnergy);
  EXPECT_EQ(parse_colorization_solver("cg"), ColorizationSolver::kConjugateGradient);
}

}  // namespace
}  // namespace unstack
