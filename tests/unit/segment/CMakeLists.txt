unstack_add_gtest(test_segment SOURCES test_segment.cpp test_evaluation.cpp test_cmd_segment.cpp
                  test_edge_model.cpp test_region_model.cpp test_colour_fill.cpp test_level_split.cpp
                  test_incremental.cpp test_synth_stacks.cpp
                  LIBS unstack_segment unstack_synth unstack_drivers unstack_driver_pcd opencv_imgcodecs
                  nlohmann_json::nlohmann_json TIMEOUT 600)
