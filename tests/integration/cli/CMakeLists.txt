unstack_add_gtest(test_cli SOURCES test_cli.cpp LIBS unstack_driver_fakenect unstack_geometry)
add_dependencies(test_cli unstack)

add_executable(fakenect_probe fakenect_probe.cpp)
target_link_libraries(fakenect_probe PRIVATE PkgConfig::FREENECT freenect_sync)
find_program(FAKENECT_EXE fakenect)
target_compile_definitions(test_cli PRIVATE FAKENECT_PROBE="$<TARGET_FILE:fakenect_probe>"
                           FAKENECT_EXE="${FAKENECT_EXE}")
add_dependencies(test_cli fakenect_probe)
