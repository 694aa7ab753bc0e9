add_library(unstack_driver_fakenect fakenect_recording.cpp fakenect_writer.cpp)
target_link_libraries(unstack_driver_fakenect PUBLIC unstack_io
                      PRIVATE unstack_warnings unstack_geometry opencv_imgcodecs)
