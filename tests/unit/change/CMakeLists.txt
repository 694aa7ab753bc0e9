unstack_add_gtest(test_change SOURCES test_change.cpp
                  LIBS unstack_change unstack_synth unstack_geometry TIMEOUT 300)
