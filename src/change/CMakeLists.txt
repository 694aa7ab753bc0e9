# Change detection (include/unstack/change/): OpenCV imgproc for morphology and components.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
add_library(unstack_change change_detector.cpp)
target_link_libraries(unstack_change PUBLIC unstack_core unstack_depth
                      PRIVATE unstack_warnings opencv_core opencv_imgproc)
target_include_directories(unstack_change SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
