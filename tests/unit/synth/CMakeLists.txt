# Under a sanitizer the libraries' renderer is not instrumented (src/synth/CMakeLists.txt): the
# renderer's own tests compile it into the test program with the sanitizers on. An object file
# of the program wins over the static library's member, which is then not linked at all.
set(unstack_checked_renderer "")
if(UNSTACK_SANITIZE_ADDRESS OR UNSTACK_SANITIZE_THREAD)
  set(unstack_checked_renderer ${PROJECT_SOURCE_DIR}/src/synth/renderer.cpp)
endif()
unstack_add_gtest(test_synth SOURCES test_ground_truth.cpp test_scenes.cpp test_render.cpp
                  test_sift.cpp ${unstack_checked_renderer}
                  LIBS unstack_synth opencv_features2d opencv_calib3d opencv_imgproc)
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
