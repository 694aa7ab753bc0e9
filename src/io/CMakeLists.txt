# Formats and replay shared by the drivers (drivers/) and the CLI.
add_library(unstack_io pnm.cpp replay.cpp indexed_recording.cpp)
target_link_libraries(unstack_io PUBLIC unstack_core PRIVATE unstack_warnings)
