unstack_add_gtest(test_plan SOURCES test_frame_plan.cpp LIBS unstack_plan nlohmann_json::nlohmann_json)
