# The viewer window under a virtual X server (Xvfb), and the --overlay / --video / --dot outputs of
# the real CLI.
unstack_add_gtest(test_viz_cli SOURCES test_viewer_xvfb.cpp test_outputs_cli.cpp
  LIBS unstack_viz unstack_synth opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
  TIMEOUT 400)
add_dependencies(test_viz_cli unstack)
