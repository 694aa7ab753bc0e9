unstack_add_gtest(test_support
  SOURCES test_relations.cpp test_inference.cpp test_order.cpp test_cmd_order.cpp test_fuzz_regressions.cpp
  LIBS unstack_support nlohmann_json::nlohmann_json)
# The CLI tests run the executable.
add_dependencies(test_support unstack)
