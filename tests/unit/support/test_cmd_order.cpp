// `unstack order` end to end, through the executable.
#include <gtest/gtest.h>

#include <fstream>
#include <ostream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.hpp"

namespace unstack {
namespace {

using nlohmann::json;
using unstack::testing::run_unstack;
using unstack::testing::TempDir;

const std::string kFig3 = std::string(UNSTACK_TEST_DATA_DIR) + "/relations/fig3.json";

std::string write(const TempDir& dir, const std::string& name, const std::string& text) {
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

/// The JSON document a successful run printed.
json output_of(const testing::CommandResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return json::parse(r.output);
}

// The checked-in Fig. 3 file gives the paper's order and the hierarchical call count.
TEST(SupportCmdOrder, Fig3FileGivesThePaperOrder) {
  const json out = output_of(run_unstack("order --relations " + kFig3 + " --target O"));
  EXPECT_EQ(out["order"], json({"O3", "O9", "O2", "O8", "O7", "O4", "O1", "O"}));
  EXPECT_EQ(out["classifier_calls"], 74);
  EXPECT_EQ(out["all_pairs_calls"], 90);
  EXPECT_EQ(out["inference"], "hierarchical");
  EXPECT_EQ(out["stable"], true);
  EXPECT_EQ(out["tree"]["root"], "O");
  EXPECT_EQ(out["tree"]["nodes"].size(), 10u);
  EXPECT_EQ(
      out["tree"]["pruned"],
      json::parse(R"([{"supporter":"O1","supported":"O3","type":"below","probability":0.62}])"));
  ASSERT_EQ(out["steps"].size(), 8u);
  EXPECT_EQ(out["steps"][0]["remove"], "O3");
  EXPECT_EQ(out["steps"][0]["frees"], json({"O2"}));
  EXPECT_EQ(out["steps"][1]["frees"], json({"O7", "O8"}));
  EXPECT_EQ(out["steps"][5]["remove"], "O4");
  EXPECT_EQ(out["steps"][5]["carries"], json({"O5", "O6"}));
  EXPECT_EQ(out["steps"][6]["frees"], json({"O"}));
  EXPECT_EQ(out["initially_free"], json({"O3", "O4", "O9"}));
  EXPECT_EQ(out["relations"].size(), 11u);
}

// --all-pairs asks every ordered pair and plans the same order.
TEST(SupportCmdOrder, AllPairsAsksEveryPair) {
  const json out = output_of(run_unstack("order --relations " + kFig3 + " --target O --all-pairs"));
  EXPECT_EQ(out["order"], json({"O3", "O9", "O2", "O8", "O7", "O4", "O1", "O"}));
  EXPECT_EQ(out["classifier_calls"], 90);
  EXPECT_EQ(out["inference"], "all-pairs");
}

// Another target of the same scene plans only what rests on it.
TEST(SupportCmdOrder, PlansForAnyTarget) {
  const json out = output_of(run_unstack("order --relations " + kFig3 + " --target O1"));
  EXPECT_EQ(out["order"], json({"O3", "O2", "O1"}));
}

// A target with nothing on it is picked at once.
TEST(SupportCmdOrder, BareTargetGivesOrderOfJustTheTarget) {
  const json out = output_of(run_unstack("order --relations " + kFig3 + " --target O9"));
  EXPECT_EQ(out["order"], json({"O9"}));
  ASSERT_EQ(out["steps"].size(), 1u);
  EXPECT_EQ(out["steps"][0]["frees"], json::array());
}

// A scene with no relations at all is fine too.
TEST(SupportCmdOrder, SceneWithoutRelations) {
  TempDir dir;
  const auto path = write(dir, "r.json", R"({"objects": ["A"], "relations": []})");
  const json out = output_of(run_unstack("order --relations " + path + " --target A"));
  EXPECT_EQ(out["order"], json({"A"}));
  EXPECT_EQ(out["classifier_calls"], 0);
}

struct BadInput {
  const char* name;
  const char* json;
  const char* target;
  const char* message;  ///< expected after "<path>: "
};

void PrintTo(const BadInput& input, std::ostream* os) { *os << input.name; }

class SupportCmdOrderBadInput : public ::testing::TestWithParam<BadInput> {};

// Each malformed file fails with exit code 3 and an error naming the file and the JSON path.
TEST_P(SupportCmdOrderBadInput, FailsWithInputErrorNamingTheProblem) {
  TempDir dir;
  const auto path = write(dir, "bad.json", GetParam().json);
  const auto r = run_unstack("order --relations " + path + " --target " + GetParam().target);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("unstack: error: " + path + ": " + GetParam().message), std::string::npos)
      << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Files, SupportCmdOrderBadInput,
    ::testing::Values(
        BadInput{"NotJson", "{\"objects\": [", "O", "not valid JSON: parse error at line 1"},
        BadInput{"RootNotObject", "[1, 2]", "O", "(root): expected an object, got array"},
        BadInput{"MissingObjects", R"({"relations": []})", "O", "objects: missing"},
        BadInput{"ObjectsNotArray", R"({"objects": "O", "relations": []})", "O",
                 "objects: expected an array, got string"},
        BadInput{"ObjectNotString", R"({"objects": ["O", 3], "relations": []})", "O",
                 "objects[1]: expected a string, got number"},
        BadInput{"DuplicateObject", R"({"objects": ["O", "A", "O"], "relations": []})", "O",
                 "objects[2]: duplicate object 'O' (also objects[0])"},
        BadInput{"EmptyScene", R"({"objects": [], "relations": []})", "O",
                 "objects: the scene is empty"},
        BadInput{"MissingRelations", R"({"objects": ["O"]})", "O", "relations: missing"},
        BadInput{"RelationNotObject", R"({"objects": ["O"], "relations": [true]})", "O",
                 "relations[0]: expected an object, got boolean"},
        BadInput{"TypeNotString",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "O", "supported": "A", "type": "below"},
                      {"supporter": "A", "supported": "O", "type": 1}]})",
                 "O", "relations[1].type: expected a string, got number"},
        BadInput{"MissingSupported",
                 R"({"objects": ["O", "A"], "relations": [{"supporter": "O", "type": "below"}]})",
                 "O", "relations[0].supported: missing"},
        BadInput{"UnknownType",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "O", "supported": "A", "type": "above"}]})",
                 "O", "relations[0].type: unknown support type 'above'"},
        BadInput{"UnknownObject",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "O", "supported": "O42", "type": "below"}]})",
                 "O", "relations[0].supported: unknown object 'O42' (not in objects)"},
        BadInput{"ProbabilityNotNumber",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "O", "supported": "A", "type": "below", "probability": "hi"}]})",
                 "O", "relations[0].probability: expected a number, got string"},
        BadInput{"ProbabilityOutOfRange",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "O", "supported": "A", "type": "below", "probability": 1.5}]})",
                 "O", "relations[0].probability: 1.500000 is not in [0, 1]"},
        BadInput{"SelfSupport",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "A", "supported": "A", "type": "below"}]})",
                 "O", "relations[0]: 'A' cannot support itself"},
        BadInput{"DuplicatePair",
                 R"({"objects": ["O", "A"], "relations": [
                      {"supporter": "O", "supported": "A", "type": "below"},
                      {"supporter": "O", "supported": "A", "type": "side"}]})",
                 "O",
                 "relations[1]: second relation with supporter 'O' and supported 'A' (first at "
                 "relations[0])"},
        BadInput{"UnknownTarget", R"({"objects": ["O", "A"], "relations": []})", "Q",
                 "target 'Q' is not one of the objects"},
        BadInput{"Cycle",
                 R"({"objects": ["O", "O1", "O2"], "relations": [
                      {"supporter": "O", "supported": "O1", "type": "below"},
                      {"supporter": "O1", "supported": "O2", "type": "below"},
                      {"supporter": "O2", "supported": "O1", "type": "side"}]})",
                 "O",
                 "the relations contain a support cycle O1 -> O2 -> O1: no object of a cycle can "
                 "be removed first"},
        BadInput{"CycleAwayFromTarget",
                 R"({"objects": ["O", "A", "X", "Y"], "relations": [
                      {"supporter": "O", "supported": "A", "type": "below"},
                      {"supporter": "X", "supported": "Y", "type": "below"},
                      {"supporter": "Y", "supported": "X", "type": "contain"}]})",
                 "O", "the relations contain a support cycle X -> Y -> X"}),
    [](const ::testing::TestParamInfo<BadInput>& info) { return std::string(info.param.name); });

// A missing file is an input error naming the file.
TEST(SupportCmdOrder, MissingFileIsAnInputError) {
  TempDir dir;
  const auto path = (dir / "absent.json").string();
  const auto r = run_unstack("order --relations " + path + " --target O");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(path + ": no such relations file"), std::string::npos) << r.output;
}

// A folder given as the relations file is an input error, not a crash.
TEST(SupportCmdOrder, DirectoryIsAnInputError) {
  TempDir dir;
  const auto r = run_unstack("order --relations " + dir.path().string() + " --target O");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(dir.path().string() + ": not a regular file"), std::string::npos)
      << r.output;
}

// Missing required options are usage errors (exit code 2).
TEST(SupportCmdOrder, MissingOptionsAreUsageErrors) {
  EXPECT_EQ(run_unstack("order --relations " + kFig3).exit_code, 2);
  EXPECT_EQ(run_unstack("order --target O").exit_code, 2);
}

}  // namespace
}  // namespace unstack
