# The depth stage (include/unstack/depth/): OpenCV ximgproc for the guided filters, no PCL; the
# offline colorization reference (colorization.hpp) on Eigen's sparse solvers.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc ximgproc)
add_library(unstack_depth depth_stage.cpp colorization.cpp)
target_link_libraries(unstack_depth PUBLIC unstack_core unstack_geometry
                      PRIVATE unstack_warnings opencv_core opencv_imgproc opencv_ximgproc)
target_include_directories(unstack_depth SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
