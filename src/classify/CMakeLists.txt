# Learned classifiers (include/unstack/classify/): structure classes (OpenCV ml logistic
# regression) and support relations (a small Eigen MLP), their features, training data and model
# files (config/models/, docs/CLASSIFY.md).
add_library(unstack_classify region_features.cpp structure_classifier.cpp model_io.cpp training.cpp
            support_classifier.cpp support_model.cpp)
target_include_directories(unstack_classify PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(unstack_classify PUBLIC unstack_core unstack_depth unstack_segment unstack_synth
                      unstack_support unstack_support_synth
                      PRIVATE unstack_warnings opencv_core opencv_imgproc opencv_features2d opencv_ml)
target_compile_definitions(unstack_classify PRIVATE
                           UNSTACK_MODELS_DIR="${UNSTACK_SOURCE_CONFIG_DIR}/models")
