unstack_add_gtest(test_core SOURCES test_image_frame.cpp test_calibration.cpp LIBS unstack_core)
