# `unstack live` without hardware: under Debian's fakenect on a real dump, and with no Kinect.
unstack_add_gtest(test_live SOURCES test_live.cpp
                  LIBS unstack_driver_fakenect unstack_pipeline unstack_geometry TIMEOUT 240)
add_dependencies(test_live unstack)
find_program(FAKENECT_EXE fakenect)
target_compile_definitions(test_live PRIVATE FAKENECT_EXE="${FAKENECT_EXE}")
