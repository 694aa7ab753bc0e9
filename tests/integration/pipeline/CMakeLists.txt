unstack_add_gtest(test_replan SOURCES test_replan.cpp
                  LIBS unstack_pipeline unstack_synth TIMEOUT 900)
