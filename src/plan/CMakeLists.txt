add_library(unstack_plan frame_plan.cpp truth.cpp scene_plan.cpp)
target_link_libraries(unstack_plan PUBLIC unstack_support unstack_core nlohmann_json::nlohmann_json
                      PRIVATE unstack_warnings)

# The tool that derived the candidate OSD support relations (docs/EVAL.md); not installed.
add_executable(osd_support_candidates tools/osd_support_candidates.cpp)
target_link_libraries(osd_support_candidates PRIVATE unstack_warnings unstack_drivers unstack_segment
                      nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
