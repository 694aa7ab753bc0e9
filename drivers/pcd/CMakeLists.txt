# The PCD reader is the project's own (pcd_format.cpp, no PCL): PCL 1.13's PCDReader corrupts the
# heap and allocates without bound on malformed files (docs/HARDENING.md, findings A and B).
add_library(unstack_driver_pcd pcd_recording.cpp pcd_format.cpp)
# tum_default_intrinsics() is the fallback when the points cannot be fitted.
target_link_libraries(unstack_driver_pcd PUBLIC unstack_io PRIVATE unstack_warnings unstack_driver_tum)
