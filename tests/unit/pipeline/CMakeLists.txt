unstack_add_gtest(test_pipeline SOURCES test_pipeline.cpp LIBS unstack_pipeline TIMEOUT 240)
