add_library(unstack_synth scene.cpp generator.cpp ground_truth.cpp renderer.cpp recording.cpp
            ground_truth_json.cpp)
target_link_libraries(unstack_synth PUBLIC unstack_core unstack_support PRIVATE unstack_warnings
                      nlohmann_json::nlohmann_json)
