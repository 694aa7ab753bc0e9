unstack_add_gtest(test_viz
  SOURCES test_overlay.cpp test_dot_sinks.cpp
  LIBS unstack_viz unstack_synth opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
