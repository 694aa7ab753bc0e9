unstack_add_gtest(test_target SOURCES test_spec.cpp test_detector.cpp test_tracker.cpp
                  LIBS unstack_target unstack_synth unstack_segment unstack_drivers
                  unstack_driver_pcd opencv_imgcodecs opencv_imgproc TIMEOUT 600)
# Detection precision / recall over the synthetic test split, and the committed templates
# (docs/TARGET.md; a tool, run by hand).
if(UNSTACK_BUILD_TOOLS)
  add_executable(target_eval target_eval.cpp)
  target_link_libraries(target_eval PRIVATE unstack_warnings unstack_testing unstack_target
                        unstack_synth unstack_segment opencv_imgcodecs)
endif()
