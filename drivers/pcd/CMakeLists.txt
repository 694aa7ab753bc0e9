# PCL stays inside this folder: no public header includes it.
add_library(unstack_driver_pcd pcd_recording.cpp)
# tum_default_intrinsics() is the fallback when the points cannot be fitted.
target_link_libraries(unstack_driver_pcd PUBLIC unstack_io
                      PRIVATE unstack_warnings unstack_driver_tum ${PCL_LIBRARIES})
target_include_directories(unstack_driver_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(unstack_driver_pcd PRIVATE ${PCL_DEFINITIONS})
