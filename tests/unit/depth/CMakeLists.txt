unstack_add_gtest(test_depth_stage SOURCES test_depth_stage.cpp LIBS unstack_depth unstack_drivers
                  unstack_driver_pcd)
unstack_add_gtest(test_colorization SOURCES test_colorization.cpp LIBS unstack_depth)
unstack_add_gtest(test_cmd_eval_depth SOURCES test_cmd_eval.cpp LIBS nlohmann_json::nlohmann_json
                  TIMEOUT 600)
