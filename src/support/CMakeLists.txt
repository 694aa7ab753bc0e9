add_library(unstack_support relations.cpp relations_json.cpp inference.cpp order.cpp
            stability.cpp)
target_link_libraries(unstack_support PUBLIC unstack_core
                      PRIVATE unstack_warnings nlohmann_json::nlohmann_json)
target_sources(unstack_support PRIVATE scene.cpp features.cpp)  # H3: scene geometry, pair features
# H3: support scenes from synthetic frames with their ground truth (kept out of unstack_support,
# which unstack_synth links).
add_library(unstack_support_synth synth_scene.cpp)
target_link_libraries(unstack_support_synth PUBLIC unstack_support unstack_synth unstack_depth
                      PRIVATE unstack_warnings)
target_sources(unstack_support PRIVATE geometric.cpp)  # H3: geometric support model
target_sources(unstack_support PRIVATE fusion.cpp)  # H3: fusion of learned and geometric
