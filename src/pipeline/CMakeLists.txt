# The streaming pipeline: stages, the sequential and oneTBB flow-graph runners, profiling, output.
# The product's stages (stages.hpp) compose the perception and planning modules.
add_library(unstack_pipeline profile.cpp runner.cpp depth_stage.cpp output.cpp stages.cpp
            perception_stages.cpp target_stage.cpp plan_stage.cpp structure_stage.cpp
            background_stage.cpp opencv_loops.cpp)
target_link_libraries(unstack_pipeline PUBLIC unstack_core unstack_geometry unstack_io
                      unstack_change unstack_depth unstack_segment unstack_target unstack_plan
                      nlohmann_json::nlohmann_json
                      PRIVATE unstack_warnings TBB::tbb opencv_core unstack_classify unstack_support)
