# The streaming pipeline: stages, the sequential and oneTBB flow-graph runners, profiling, output.
add_library(unstack_pipeline profile.cpp runner.cpp depth_stage.cpp output.cpp stages.cpp)
target_link_libraries(unstack_pipeline PUBLIC unstack_core unstack_geometry unstack_io
                      nlohmann_json::nlohmann_json PRIVATE unstack_warnings TBB::tbb)
