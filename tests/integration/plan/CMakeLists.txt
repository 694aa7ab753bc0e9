unstack_add_gtest(test_plan_cli SOURCES test_plan_cli.cpp
                  LIBS unstack_synth nlohmann_json::nlohmann_json TIMEOUT 600)
add_dependencies(test_plan_cli unstack)
