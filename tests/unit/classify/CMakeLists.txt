unstack_add_gtest(test_classify
  SOURCES test_structure.cpp test_support_classifier.cpp test_cmd_train.cpp
  LIBS unstack_classify unstack_drivers nlohmann_json::nlohmann_json opencv_core
  TIMEOUT 900)
# The CLI tests run the executable.
add_dependencies(test_classify unstack)
