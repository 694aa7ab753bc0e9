unstack_add_gtest(test_depth_stage SOURCES test_depth_stage.cpp LIBS unstack_depth unstack_drivers
                  unstack_driver_pcd)
unstack_add_gtest(test_colorization SOURCES test_colorization.cpp LIBS unstack_depth)
