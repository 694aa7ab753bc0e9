add_library(unstack_core error.cpp calibration.cpp allocator.cpp)
target_include_directories(unstack_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(unstack_core PUBLIC Eigen3::Eigen PRIVATE unstack_warnings yaml-cpp)
