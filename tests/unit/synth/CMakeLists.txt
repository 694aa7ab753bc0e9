unstack_add_gtest(test_synth SOURCES test_ground_truth.cpp test_scenes.cpp test_render.cpp
                  LIBS unstack_synth)
