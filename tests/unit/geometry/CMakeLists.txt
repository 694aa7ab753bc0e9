unstack_add_gtest(test_geometry SOURCES test_depth.cpp LIBS unstack_geometry)
