# Faults in the stream through the real CLI: signals, stalls, cut files, blank / NaN frames, knocks.
unstack_add_gtest(test_faults SOURCES test_faults.cpp LIBS unstack_io unstack_driver_fakenect nlohmann_json::nlohmann_json TIMEOUT 600)
add_dependencies(test_faults unstack)
