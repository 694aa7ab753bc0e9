// Calibration inputs the fuzzer (tests/fuzz/fuzz_calibration.cpp, docs/HARDENING.md) found
// breaking the save/load round trip, kept so that the fix stays fixed.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "test_support.hpp"
#include "unstack/core/calibration.hpp"
#include "unstack/core/error.hpp"

namespace unstack {
namespace {

using unstack::testing::TempDir;

const char* const kBody =
    "depth: {fx: 3.6, fy: 3.6, cx: 1.5, cy: 1.5, width: 4, height: 4}\n"
    "rgb: {fx: 1.2, fy: 3.2, cx: 1.5, cy: 1.5, width: 4, height: 4}\n"
    "R_CD: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
    "t_CD: [0.025, 0, 0]\n"
    "disparity: {a: 351.3, b: 1092.5, min_raw: 0, max_raw: 2046, min_z: 0.3, max_z: 10.0}\n";

Calibration load_text(const TempDir& dir, const std::string& text) {
  const auto path = dir / "in.yaml";
  std::ofstream(path) << text;
  return load_calibration(path.string());
}

// save_calibration() put the name between double quotes unescaped: the fuzzer's name `2fuzz-4x4"`
// (a plain YAML scalar ending in a quote) was written as "2fuzz-4x4"" and the file did not load.
TEST(FuzzRegressions, CalibrationNameWithAQuoteSurvivesSaveAndLoad) {
  const TempDir dir;
  const Calibration c = load_text(dir, std::string("name: 2fuzz-4x4\"\n") + kBody);
  EXPECT_EQ(c.name, "2fuzz-4x4\"");
  const auto saved = (dir / "saved.yaml").string();
  save_calibration(c, saved);
  EXPECT_EQ(load_calibration(saved), c);
}

// The same for the other characters that need escaping in a double-quoted YAML scalar.
TEST(FuzzRegressions, CalibrationNamesThatNeedEscapingRoundTrip) {
  const TempDir dir;
  for (const std::string name : {"a\"b\\c", "two\nlines", "tab\there", "k\xc3\xa4mera", "#x: [y]"}) {
    Calibration c = load_text(dir, std::string("name: x\n") + kBody);
    c.name = name;
    const auto saved = (dir / "saved.yaml").string();
    save_calibration(c, saved);
    EXPECT_EQ(load_calibration(saved).name, name);
  }
}

// The fuzzer's second name: bytes that are not UTF-8 ("\x92\x86\x8a..."). yaml-cpp loads them
// as they are, and its emitter then writes something else, so the round trip changed the name.
// load_calibration() now rejects a name that is not UTF-8 text.
TEST(FuzzRegressions, CalibrationNameThatIsNotUtf8IsAConfigError) {
  const TempDir dir;
  try {
    (void)load_text(dir, std::string("name: \"\x92\x86\x8a\xd2\x94\x96\x91\x94" "ct\"\n") + kBody);
    FAIL() << "load_calibration accepted a name that is not UTF-8";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "name");
    EXPECT_NE(std::string(e.what()).find("is not valid UTF-8 text"), std::string::npos) << e.what();
  }
  // Valid multi-byte UTF-8 (2, 3 and 4 bytes) is still a name.
  EXPECT_EQ(load_text(dir, std::string("name: \"k\xc3\xa4m \xe2\x82\xac \xf0\x9f\x93\xb7\"\n") + kBody).name,
            "k\xc3\xa4m \xe2\x82\xac \xf0\x9f\x93\xb7");
}

}  // namespace
}  // namespace unstack
