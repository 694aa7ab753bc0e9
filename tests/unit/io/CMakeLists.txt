unstack_add_gtest(test_io SOURCES test_pnm.cpp test_fakenect.cpp test_sources.cpp test_replay.cpp test_fuzz_regressions.cpp
                  LIBS unstack_io unstack_drivers unstack_driver_fakenect unstack_driver_nyu
                       unstack_driver_tum unstack_driver_pcd unstack_geometry opencv_imgcodecs)
