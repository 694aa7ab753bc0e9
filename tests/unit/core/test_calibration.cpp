#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "test_support.hpp"
#include "unstack/core/calibration.hpp"
#include "unstack/core/error.hpp"

namespace unstack {
namespace {

using testing::TempDir;

std::string nyu_yaml() { return std::string(UNSTACK_CONFIG_DIR) + "/calibration/nyu-kinect.yaml"; }

// The bundled YAML is the compiled-in default, value for value.
TEST(Calibration, BundledNyuFileEqualsDefault) {
  EXPECT_EQ(load_calibration(nyu_yaml()), Calibration::nyu_default());
}

// Save then load gives the same calibration exactly.
TEST(Calibration, SaveLoadRoundTrip) {
  TempDir tmp;
  Calibration c = Calibration::nyu_default();
  c.name = "unit";
  c.t_CD = {0.0251234567891, -0.0003, 0.0007};
  save_calibration(c, (tmp / "c.yaml").string());
  EXPECT_EQ(load_calibration((tmp / "c.yaml").string()), c);
}

std::string with_replaced(const std::string& from, const std::string& to) {
  std::ifstream in(nyu_yaml());
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

struct BadCase {
  std::string from, to, key, message;
};

class CalibrationBadValue : public ::testing::TestWithParam<BadCase> {};

// Each invalid value is refused with an error naming the file and the key.
TEST_P(CalibrationBadValue, NamesFileAndKey) {
  const BadCase& c = GetParam();
  TempDir tmp;
  const std::string path = (tmp / "bad.yaml").string();
  std::ofstream(path) << with_replaced(c.from, c.to);
  try {
    load_calibration(path);
    FAIL() << "accepted " << c.to;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), c.key);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Values, CalibrationBadValue,
    ::testing::Values(BadCase{"fx: 518.8579", "fx: .nan", "rgb.fx", "finite"},
                      BadCase{"fx: 582.6245", "fx: .inf", "depth.fx", "finite"},
                      BadCase{"fy: 519.4696", "fy: -3", "rgb.fy", "positive"},
                      BadCase{"cx: 325.5824", "cx: abc", "rgb.cx", "must be a number"},
                      BadCase{"cy: 253.7362", "cy: 900", "rgb.cy", "inside the image"},
                      BadCase{"t_CD: [0.025032, -0.000293, 0.000662]", "t_CD: [0.02, .nan, 0]",
                              "t_CD", "finite"},
                      BadCase{"t_CD: [0.025032, -0.000293, 0.000662]", "t_CD: [0.02, 0]", "t_CD",
                              "list of 3"},
                      BadCase{"R_CD: [1, 0, 0, 0, 1, 0, 0, 0, 1]", "R_CD: [2, 0, 0, 0, 1, 0, 0, 0, 1]",
                              "R_CD", "rotation"},
                      BadCase{"  max_z: 10.0", "  max_z: 0.1", "disparity.max_z", "greater"},
                      BadCase{"rgb:\n  fx: 518.8579", "rgb:\n  fx: [1, 2]", "rgb.fx",
                              "must be a number"}));

// A missing file, a missing section and broken YAML each say so.
TEST(Calibration, MissingFileSectionAndBrokenYaml) {
  TempDir tmp;
  try {
    load_calibration((tmp / "absent.yaml").string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  std::ofstream((tmp / "nodepth.yaml").string()) << "rgb: {fx: 1, fy: 1, cx: 1, cy: 1}\nt_CD: [0,0,0]\n";
  try {
    load_calibration((tmp / "nodepth.yaml").string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "depth");
  }
  std::ofstream((tmp / "broken.yaml").string()) << "depth: [unclosed\n";
  EXPECT_THROW(load_calibration((tmp / "broken.yaml").string()), ConfigError);
  std::ofstream((tmp / "empty.yaml").string()) << "";
  EXPECT_THROW(load_calibration((tmp / "empty.yaml").string()), ConfigError);
}

// The disparity model follows NYU's formula, and 2047 / out-of-range values are invalid.
TEST(DisparityModel, NyuFormulaAndInvalidValues) {
  const DisparityModel m;
  EXPECT_FLOAT_EQ(m.to_metres(800), static_cast<float>(351.3 / (1092.5 - 800)));
  EXPECT_EQ(m.to_metres(2047), 0.0f);
  EXPECT_EQ(m.to_metres(1092), 0.0f);   // 702 m: beyond max_z
  EXPECT_EQ(m.to_metres(1100), 0.0f);   // negative: past the model's pole
  EXPECT_NEAR(m.to_metres(0), 351.3 / 1092.5, 1e-6);  // 0.32 m: inside [min_z, max_z]
  DisparityModel nyu_projection = m;
  nyu_projection.min_raw = 600;  // NYU's projection code drops raw < 600
  EXPECT_EQ(nyu_projection.to_metres(599), 0.0f);
  EXPECT_GT(nyu_projection.to_metres(600), 0.0f);
  EXPECT_EQ(m.to_raw(1.0), static_cast<std::uint16_t>(std::lround(1092.5 - 351.3)));
  EXPECT_EQ(m.to_raw(0.0), 2047);
  EXPECT_EQ(m.to_raw(50.0), 2047);
  for (int raw = 0; raw < 2047; ++raw) {
    const float z = m.to_metres(raw);
    if (z > 0) {
      EXPECT_EQ(m.to_raw(z), raw) << raw;
    }
  }
}

}  // namespace
}  // namespace unstack
