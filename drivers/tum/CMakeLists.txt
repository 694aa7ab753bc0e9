add_library(unstack_driver_tum tum.cpp)
target_link_libraries(unstack_driver_tum PUBLIC unstack_io
                      PRIVATE unstack_warnings opencv_imgcodecs opencv_imgproc)
