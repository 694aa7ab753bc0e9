# `unstack track` end to end (runs the executable: build it first).
unstack_add_gtest(test_track_cli SOURCES test_track_cli.cpp
                  LIBS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_core TIMEOUT 600)
add_dependencies(test_track_cli unstack)
