// Parsing of --target specs and where templates are looked for.
#include <gtest/gtest.h>

#include "unstack/target/spec.hpp"

namespace {

using namespace unstack::target;

TEST(TargetSpec, ParsesEveryKind) {
  const TargetSpec r = parse_target("region:12");
  EXPECT_EQ(r.kind, SpecKind::kRegion);
  EXPECT_EQ(r.id, 12);
  const TargetSpec p = parse_target("px:320,240");
  EXPECT_EQ(p.kind, SpecKind::kPixel);
  EXPECT_EQ(p.x, 320);
  EXPECT_EQ(p.y, 240);
  const TargetSpec l = parse_target("label:3");
  EXPECT_EQ(l.kind, SpecKind::kLabel);
  EXPECT_EQ(l.id, 3);
  const TargetSpec t = parse_target("template:cereal");
  EXPECT_EQ(t.kind, SpecKind::kTemplate);
  EXPECT_EQ(t.name, "cereal");
  EXPECT_EQ(t.text, "template:cereal");
}

TEST(TargetSpec, BadSyntaxIsAUsageErrorThatQuotesTheSpec) {
  for (const char* bad : {"region", "region:", "region:0", "region:x1", "region:70000", "px:3",
                          "px:3,", "px:-1,2", "px:1,2,3", "label:", "template:", "box:3", ""}) {
    try {
      (void)parse_target(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const SpecError& e) {
      EXPECT_EQ(e.exit_code(), unstack::ExitCode::kUsage);
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("region:N, px:X,Y"), std::string::npos) << e.what();
    }
  }
  try {
    (void)parse_target("px:1,2,3");
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("'2,3' is not a whole number"), std::string::npos) << e.what();
  }
}

TEST(TargetSpec, TemplateNamesResolveInTheTemplatesFolderAndPathsStayPaths) {
  EXPECT_EQ(template_path("cereal", "/cfg/templates"), "/cfg/templates/cereal.png");
  EXPECT_EQ(template_path("/tmp/a.png", "/cfg/templates"), "/tmp/a.png");
  EXPECT_EQ(template_path("crop.jpg", "/cfg/templates"), "crop.jpg");
  EXPECT_EQ(template_path("sub/x", "/cfg/templates"), "sub/x");
}

}  // namespace
