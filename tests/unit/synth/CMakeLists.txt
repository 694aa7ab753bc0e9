unstack_add_gtest(test_synth SOURCES test_ground_truth.cpp test_scenes.cpp test_render.cpp
                  test_sift.cpp LIBS unstack_synth opencv_features2d opencv_calib3d opencv_imgproc)
# Runs the `unstack` executable: build it first (the test target depends on it).
unstack_add_gtest(test_synth_cli SOURCES test_cli.cpp
                  LIBS unstack_synth unstack_driver_fakenect nlohmann_json::nlohmann_json)
add_dependencies(test_synth_cli unstack)
# The synthetic-vs-real comparison behind docs/SYNTH.md (a tool, run by hand).
if(UNSTACK_BUILD_TOOLS)
  add_executable(synth_compare synth_compare.cpp)
  target_link_libraries(synth_compare PRIVATE unstack_warnings unstack_synth unstack_geometry
                        unstack_drivers opencv_imgproc opencv_imgcodecs)
endif()
