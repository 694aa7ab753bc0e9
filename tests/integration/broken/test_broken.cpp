// Broken inputs through the real `unstack` executable (docs/HARDENING.md, "Broken inputs"): each
// gives a clear message naming the file and the fault, a documented exit code (3 input, 4 config),
// and never a crash or a hang (run_unstack kills after its timeout: exit -1 / 124 would fail).
// The broken files are made here from a synthetic dump and from the shared OSD scenes, never
// committed; the huge ones are sparse.
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::run_unstack;
using testing::TempDir;

struct Expect {
  int exit_code;
  std::vector<std::string> says;  ///< each must appear in the output
};

void expect_run(const std::string& args, const Expect& e, int timeout_s = 60) {
  const auto r = run_unstack(args, timeout_s);
  EXPECT_EQ(r.exit_code, e.exit_code) << "unstack " << args << "\n" << r.output;
  for (const auto& s : e.says) {
    EXPECT_NE(r.output.find(s), std::string::npos) << "unstack " << args << ": no '" << s << "' in\n"
                                                   << r.output;
  }
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Sanitizer"), std::string::npos) << r.output;
}

std::vector<std::string> index_lines(const fs::path& dump) {
  std::ifstream in(dump / "INDEX.txt");
  std::vector<std::string> v;
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

void write_index(const fs::path& dump, const std::vector<std::string>& lines) {
  std::ofstream out(dump / "INDEX.txt");
  for (const auto& l : lines) out << l << "\n";
}

std::vector<std::string> of_type(const std::vector<std::string>& lines, char type) {
  std::vector<std::string> v;
  for (const auto& l : lines) {
    if (!l.empty() && l[0] == type) v.push_back(l);
  }
  return v;
}

/// One synthetic 12-frame dump (written once), copied for every case.
class Broken : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const auto r = run_unstack("convert synth:3:sequence:12 --to " + (dir_->path() / "dump").string(), 180);
    // Not an ASSERT here: a fatal failure in SetUpTestSuite makes gtest skip the tests, and CTest
    // reports a skip, not a failure. Every test fails in SetUp instead.
    setup_error_ = r.exit_code == 0 ? "" : "unstack convert failed (" + std::to_string(r.exit_code) + "): " + r.output;
  }
  void SetUp() override { ASSERT_TRUE(setup_error_.empty()) << setup_error_; }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  fs::path copy_dump(const std::string& name) {
    const fs::path to = tmp_ / name;
    fs::copy(dir_->path() / "dump", to, fs::copy_options::recursive);
    return to;
  }
  static std::string depth_file(const fs::path& dump, std::size_t k) { return of_type(index_lines(dump), 'd').at(k); }

  static TempDir* dir_;
  static inline std::string setup_error_;
  TempDir tmp_;
};
TempDir* Broken::dir_ = nullptr;

// --- fakenect dumps -----------------------------------------------------------------------------

TEST_F(Broken, TruncatedDepthFile) {
  const auto d = copy_dump("trunc");
  const auto f = depth_file(d, 0);
  fs::resize_file(d / f, 1000);
  expect_run("info --strict " + d.string(), {3, {f, "truncated pixel data: 983 bytes of 614400"}});
  // Without --strict the replay skips and counts the frame.
  expect_run("replay " + d.string(), {0, {"skipped corrupt frame", f, "1 corrupt skipped"}});
  expect_run("replay --strict " + d.string(), {3, {f, "truncated pixel data"}});
}

TEST_F(Broken, WrongHeader) {
  const auto d = copy_dump("hdr");
  const auto f = depth_file(d, 1);
  std::fstream(d / f, std::ios::in | std::ios::out | std::ios::binary).write("P2", 2);
  expect_run("info --strict " + d.string(), {3, {f, "not a binary PGM/PPM (expected magic P5 or P6)"}});
}

TEST_F(Broken, WrongSize) {
  const auto d = copy_dump("size");
  const auto f = depth_file(d, 2);
  std::ofstream(d / f, std::ios::binary) << "P5 320 240 65535\n" << std::string(320 * 240 * 2, '\0');
  expect_run("info --strict " + d.string(), {3, {f, "image is 320x240, expected 640x480"}});
}

TEST_F(Broken, AbsurdDimensions) {
  const auto d = copy_dump("absurd");
  const auto f = depth_file(d, 0);
  std::ofstream(d / f, std::ios::binary) << "P5 100000 100000 65535\n" << std::string(100, '\0');
  expect_run("info --strict " + d.string(), {3, {f, "absurd dimensions 100000x100000"}});
}

TEST_F(Broken, HugeSparseDepthFile) {
  const auto d = copy_dump("huge");
  const auto f = depth_file(d, 0);
  std::ofstream(d / f, std::ios::binary) << "P5 640 480 65535\n";
  fs::resize_file(d / f, 20ull << 30);  // 20 GiB, sparse: nothing is written
  expect_run("info --strict " + d.string(), {3, {f, "file is 21474836480 bytes, more than the"}});
}

TEST_F(Broken, EmptyIndex) {
  const auto d = copy_dump("noidx");
  std::ofstream(d / "INDEX.txt").close();
  expect_run("info " + d.string(), {3, {"INDEX.txt: lists no depth frame"}});
}

TEST_F(Broken, TimestampsOutOfOrder) {
  const auto d = copy_dump("order");
  auto lines = index_lines(d);
  std::vector<std::size_t> depth;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i][0] == 'd') depth.push_back(i);
  }
  std::swap(lines[depth[3]], lines[depth[5]]);
  write_index(d, lines);
  expect_run("info --strict " + d.string(), {3, {"INDEX.txt:", "host time goes backwards", "entry skipped"}});
  expect_run("info " + d.string(), {0, {"frames        10", "host time goes backwards"}});
}

TEST_F(Broken, RgbMissingForAStretch) {
  const auto d = copy_dump("norgb");
  auto lines = index_lines(d);
  const auto rgb = of_type(lines, 'r');
  std::erase_if(lines, [&](const std::string& l) {
    return std::find(rgb.begin() + 2, rgb.begin() + 8, l) != rgb.begin() + 8;
  });
  write_index(d, lines);
  expect_run("info --strict " + d.string(), {3, {"INDEX.txt: 4 depth frame(s) have no RGB image"}});
  expect_run("replay " + d.string(), {0, {"replayed 12 frames"}});
}

TEST_F(Broken, DepthMissingForAStretch) {
  const auto d = copy_dump("nodepth");
  auto lines = index_lines(d);
  const auto depth = of_type(lines, 'd');
  std::erase_if(lines, [&](const std::string& l) {
    return std::find(depth.begin() + 2, depth.begin() + 8, l) != depth.begin() + 8;
  });
  write_index(d, lines);
  expect_run("info --strict " + d.string(), {3, {"INDEX.txt:", "6 RGB images in a row have no depth frame"}});
  expect_run("replay " + d.string(), {0, {"replayed 6 frames"}});
}

TEST_F(Broken, IndexNamesMissingFiles) {
  const auto d = copy_dump("missing");
  std::vector<std::string> gone;
  for (std::size_t k = 3; k < 6; ++k) {
    gone.push_back(depth_file(d, k));
    fs::remove(d / gone.back());
  }
  expect_run("info --strict " + d.string(), {3, {gone[0], gone[2], "cannot open: No such file or directory", "3 corrupt"}});
  expect_run("replay --strict " + d.string(), {3, {gone[0], "(frame 3): cannot open"}});
}

TEST_F(Broken, NanInDumpCalibration) {
  const auto d = copy_dump("nancal");
  std::ifstream in(d / "calibration.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), {});
  yaml = std::regex_replace(yaml, std::regex("fx: [0-9.eE+-]+"), "fx: .nan", std::regex_constants::format_first_only);
  std::ofstream(d / "calibration.yaml") << yaml;
  expect_run("info " + d.string(), {4, {"calibration.yaml", "fx", "must be a finite number"}});
}

// --- calibration YAML given with --calibration -------------------------------------------------

TEST_F(Broken, CalibrationValuesAndKeysOfTheWrongType) {
  const auto d = copy_dump("cal");
  const std::string t = "t_CD: [0, 0, 0]\n";
  const std::string good = "name: bad\ndepth: {fx: 580, fy: 580, cx: 320, cy: 240}\n"
                           "rgb: {fx: 520, fy: 520, cx: 320, cy: 240}\n";
  struct Case {
    std::string yaml, says;
  };
  const std::vector<Case> cases = {
      {"name: bad\ndepth: {fx: .inf, fy: 580, cx: 320, cy: 240}\nrgb: {fx: 520, fy: 520, cx: 320, cy: 240}\n" + t,
       "depth.fx"},
      {"name: bad\ndepth: {fx: 580, fy: 580, cx: .nan, cy: 240}\nrgb: {fx: 520, fy: 520, cx: 320, cy: 240}\n" + t,
       "depth.cx"},
      {"name: bad\ndepth: {fx: abc, fy: 580, cx: 320, cy: 240}\nrgb: {fx: 520, fy: 520, cx: 320, cy: 240}\n" + t,
       "depth.fx"},
      {"name: bad\ndepth: [1, 2, 3]\nrgb: {fx: 520, fy: 520, cx: 320, cy: 240}\n", "depth"},
      {good + "R_CD: 7\n", "R_CD"},
      {good + "t_CD: [a, b, c]\n", "t_CD"},
      {"- just\n- a list\n", "must be a YAML map"},
      {"", "must be a YAML map"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto file = tmp_ / ("cal" + std::to_string(i) + ".yaml");
    std::ofstream(file) << cases[i].yaml;
    expect_run("info --calibration " + file.string() + " " + d.string(), {4, {file.string(), cases[i].says}});
  }
}

// --- PCD ----------------------------------------------------------------------------------------

TEST_F(Broken, EmptyAndHugeSparsePcd) {
  const auto empty = tmp_ / "empty.pcd";
  std::ofstream(empty).close();
  expect_run("info " + empty.string(), {3, {empty.string(), "PCD header: empty file"}});
  const auto huge = tmp_ / "huge.pcd";
  std::ofstream(huge).close();
  fs::resize_file(huge, 20ull << 30);  // 20 GiB of zeros, sparse
  expect_run("info " + huge.string(), {3, {huge.string(), "PCD header: no DATA line in the first 64 KiB"}}, 30);
  // A real header followed by a sparse 20 GiB of zeros: the declared data fits, the block is no LZF.
  const auto tail = tmp_ / "hugetail.pcd";
  std::ofstream(tail) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 640\n"
                         "HEIGHT 480\nPOINTS 307200\nDATA binary\n";
  fs::resize_file(tail, 20ull << 30);
  expect_run("info " + tail.string(), {0, {"frames        1"}}, 60);
}

TEST_F(Broken, TruncatedAndGarbledOsdScenes) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn3.pcd");
  const auto src = testing::real_data("osd-learn/learn3.pcd");
  const auto half = tmp_ / "half.pcd";
  fs::copy_file(src, half);
  fs::resize_file(half, fs::file_size(src) / 2);
  expect_run("info " + half.string(), {3, {half.string(), "binary_compressed sizes", "do not fit a file of"}});
  // The header says 4x more points than the block holds.
  std::ifstream in(src, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const auto wide = tmp_ / "wide.pcd";
  std::ofstream(wide, std::ios::binary) << std::regex_replace(bytes, std::regex("WIDTH 640\nHEIGHT 480\n(VIEWPOINT[^\n]*\n)POINTS 307200"),
                                                              "WIDTH 1280\nHEIGHT 960\n$1POINTS 1228800", std::regex_constants::format_first_only);
  expect_run("info " + wide.string(), {3, {wide.string(), "declares 1228800 points"}});
  const auto absurd = tmp_ / "absurd.pcd";
  std::ofstream(absurd) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000\nHEIGHT 100000\nDATA binary\n";
  expect_run("info " + absurd.string(), {3, {absurd.string(), "PCD header: absurd number of points"}});
  const auto wrong = tmp_ / "wrong.pcd";
  std::ofstream(wrong) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nDATA lzma\n";
  expect_run("info " + wrong.string(), {3, {wrong.string(), "DATA 'lzma' is not ascii, binary or binary_compressed"}});
  const auto nan = tmp_ / "nan.pcd";  // every point NaN: a frame with no valid depth, not an error
  std::string body;
  for (int i = 0; i < 16; ++i) body += "nan nan nan\n";
  std::ofstream(nan) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4\nHEIGHT 4\nDATA ascii\n" << body;
  expect_run("info " + nan.string(), {0, {"valid depth   0.0 %"}});
}

// --- other inputs -------------------------------------------------------------------------------

TEST_F(Broken, NotARecording) {
  const auto d = tmp_ / "notrec";
  fs::create_directories(d);
  std::ofstream(d / "notes.txt") << "hello\n";
  expect_run("info " + d.string(), {3, {d.string(), "not a recording"}});
  expect_run("replay " + (tmp_ / "absent").string(), {3, {"absent"}});
  expect_run("info synth:abc", {3, {"synth:abc"}});
}

TEST_F(Broken, TumListsOutOfOrderAndMissingImages) {
  const auto d = tmp_ / "tum";
  fs::create_directories(d);
  std::ofstream(d / "rgb.txt") << "1.0 rgb/1.png\n2.0 rgb/2.png\n";
  std::ofstream(d / "depth.txt") << "2.0 depth/2.png\n1.0 depth/1.png\n";
  expect_run("info " + d.string(), {3, {"depth.txt", "line 2"}});
  std::ofstream(d / "depth.txt") << "1.0 depth/1.png\n2.0 depth/2.png\n";
  expect_run("info --strict " + d.string(), {3, {"depth/1.png"}});
}

TEST_F(Broken, RelationsJson) {
  struct Case {
    std::string json, says;
  };
  const std::vector<Case> cases = {
      {"", "not valid JSON"},
      {"{\"objects\": [", "not valid JSON"},
      {"[1, 2, 3]", ""},
      {"{\"objects\": 7}", "objects"},
      {"{\"objects\": [{\"id\": 1e400}]}", "not valid JSON"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto file = tmp_ / ("rel" + std::to_string(i) + ".json");
    std::ofstream(file) << cases[i].json;
    expect_run("order --relations " + file.string() + " --target O", {3, {file.string(), cases[i].says}});
  }
}

}  // namespace
}  // namespace unstack
