add_library(unstack_support relations.cpp relations_json.cpp inference.cpp order.cpp)
target_link_libraries(unstack_support PUBLIC unstack_core
                      PRIVATE unstack_warnings nlohmann_json::nlohmann_json)
target_sources(unstack_support PRIVATE scene.cpp features.cpp)  # H3: scene geometry, pair features
