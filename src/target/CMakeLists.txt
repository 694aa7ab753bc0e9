# Target detection (SIFT + RANSAC on a template) and tracking (include/unstack/target/).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d video)
add_library(unstack_target spec.cpp detector.cpp tracker.cpp)
target_link_libraries(unstack_target PUBLIC unstack_core unstack_segment nlohmann_json::nlohmann_json
                      PRIVATE unstack_warnings opencv_core opencv_imgproc opencv_imgcodecs
                      opencv_features2d opencv_calib3d opencv_video)
target_compile_definitions(unstack_target PRIVATE
                           UNSTACK_TEMPLATES_DIR="${UNSTACK_SOURCE_CONFIG_DIR}/templates")
