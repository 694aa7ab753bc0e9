// libFuzzer target: the relations JSON of `unstack order` (parse_relations_json), then what the
// command does with an accepted file: cycle check, table classifier, hierarchical inference and the
// support plan for the first and the last object.
#include <cstdint>
#include <string_view>

#include "fuzz_support.hpp"
#include "unstack/support/inference.hpp"
#include "unstack/support/order.hpp"
#include "unstack/support/relations_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_errors([&] {
    const support::RelationsFile f = support::parse_relations_json(text, "<fuzz>");
    if (f.objects.empty()) fuzz::fail("parser accepted a scene without objects");
    if (support::find_support_cycle(f.objects.size(), f.relations)) return;
    // The parser promises what TableClassifier requires; std::invalid_argument here is a finding.
    support::TableClassifier classifier(f.objects.size(), f.relations);
    for (const support::RegionId target : {support::RegionId{0}, f.objects.size() - 1}) {
      const auto inference = support::infer_hierarchical(classifier, f.objects.size(), target);
      const auto plan = support::plan_support_order(f.objects.size(), target, inference.relations);
      if (plan.order.empty() || plan.order.back() != target) {
        fuzz::fail("the plan does not end with the target");
      }
    }
  });
  return 0;
}
