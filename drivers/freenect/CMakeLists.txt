# The live Kinect v1 driver over libfreenect's sync API. libfreenect's headers are used only in
# live_source.cpp; the public header (include/unstack/drivers/freenect.hpp) does not name them.
# Never link this with -z now: Debian's fakenect mock lacks some libfreenect symbols (KINECT.md).
add_library(unstack_driver_freenect live_source.cpp)
target_include_directories(unstack_driver_freenect PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(unstack_driver_freenect PUBLIC unstack_io
                      PRIVATE unstack_warnings PkgConfig::FREENECT freenect_sync Threads::Threads)
find_package(Threads REQUIRED)
