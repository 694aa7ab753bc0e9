unstack_add_gtest(test_support
  SOURCES test_relations.cpp test_inference.cpp test_order.cpp test_cmd_order.cpp test_fuzz_regressions.cpp
          test_stability.cpp
  LIBS unstack_support nlohmann_json::nlohmann_json)
# The CLI tests run the executable.
add_dependencies(test_support unstack)
# H3: scene geometry, pair features, geometric model, fusion.
unstack_add_gtest(test_support_features
  SOURCES test_scene.cpp test_features.cpp test_geometric.cpp test_fusion.cpp
  LIBS unstack_support)
unstack_add_gtest(test_support_scene_synth  # H3: scenes from synthetic frames
  SOURCES test_scene_synth.cpp test_geometric_synth.cpp
  LIBS unstack_support_synth)
if(TARGET unstack_classify)  # H3: learned vs geometric vs fused on synthetic scenes
  unstack_add_gtest(test_support_fusion_synth SOURCES test_fusion_synth.cpp
                    LIBS unstack_support_synth unstack_classify)
endif()
