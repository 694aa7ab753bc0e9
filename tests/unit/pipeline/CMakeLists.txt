unstack_add_gtest(test_pipeline SOURCES test_pipeline.cpp test_smooth_stage_layout.cpp
                  LIBS unstack_pipeline TIMEOUT 240)
unstack_add_gtest(test_perception_stages SOURCES test_perception_stages.cpp
                  LIBS unstack_pipeline unstack_synth TIMEOUT 600)
unstack_add_gtest(test_background_stage SOURCES test_background_stage.cpp
                  LIBS unstack_pipeline opencv_core TBB::tbb
                  TIMEOUT 120)
