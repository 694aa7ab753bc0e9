// Relations files the fuzzer (tests/fuzz/fuzz_relations.cpp, docs/HARDENING.md) found escaping
// the parser's error handling, kept so that the fix stays fixed.
#include <gtest/gtest.h>

#include <string>

#include "unstack/core/error.hpp"
#include "unstack/support/relations_json.hpp"

namespace unstack {
namespace {

// A number beyond double's range ("666E6666") makes nlohmann throw out_of_range.406, not a
// parse_error; only parse_error was caught, so `unstack order` died with exit 1 (internal) on a
// bad input file instead of exit 3. It is an InputError now.
TEST(FuzzRegressions, RelationsNumberOutOfRangeIsAnInputError) {
  const std::string text =
      R"({"objects": ["a", "b"], "relations": [{"supporter": "a", "supported": "b", )"
      R"("type": "below", "probability": 666E6666}]})";
  try {
    (void)support::parse_relations_json(text, "scene.json");
    FAIL() << "a probability of 666E6666 was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "scene.json");
    EXPECT_EQ(std::string(e.what()), "scene.json: not valid JSON: number overflow parsing '666E6666'");
  }
}

// The library function keeps the command's messages (tests/unit/support/test_cmd_order.cpp checks
// them through the executable): here the position of a syntax error.
TEST(FuzzRegressions, RelationsSyntaxErrorNamesLineAndColumn) {
  try {
    (void)support::parse_relations_json("{\"objects\": [\"a\"],\n \"relations\": [}", "s.json");
    FAIL() << "broken JSON was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.starts_with("s.json: not valid JSON: parse error at line 2, column 16: "
                                 "syntax error while parsing value - unexpected '}'"))
        << what;
  }
}

}  // namespace
}  // namespace unstack
