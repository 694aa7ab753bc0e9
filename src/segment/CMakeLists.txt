# Segmentation (include/unstack/segment/). PCL only in pcl_baselines.cpp (the peers evaluated and
# benchmarked against); the segmenter itself needs no PCL.
find_package(PCL 1.10 REQUIRED COMPONENTS common features segmentation search kdtree octree)
add_library(unstack_segment segmenter.cpp edge_model.cpp forest_model.cpp region_merge.cpp colour_fill.cpp level_split.cpp evaluation.cpp segmentation_io.cpp
            pcl_baselines.cpp)
target_link_libraries(unstack_segment PUBLIC unstack_core unstack_geometry unstack_depth
                      PRIVATE unstack_warnings nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc opencv_ml
                      ${PCL_LIBRARIES})
target_include_directories(unstack_segment SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(unstack_segment PRIVATE ${PCL_DEFINITIONS}
                           UNSTACK_MODELS_DIR="${UNSTACK_SOURCE_CONFIG_DIR}/models")
