# Google Benchmark programs, one per stage, written to <build>/bench/.
find_package(benchmark REQUIRED)

function(unstack_add_benchmark name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES} product_allocator.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark_main unstack_warnings unstack_testing
                        unstack_core ${B_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()

unstack_add_benchmark(bench_frame SOURCES bench_frame.cpp
                      LIBS unstack_geometry unstack_driver_fakenect)
unstack_add_benchmark(bench_support SOURCES bench_support.cpp LIBS unstack_support)
unstack_add_benchmark(bench_synth SOURCES bench_synth.cpp LIBS unstack_synth)
if(TARGET unstack_segment AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_segment.cpp)
  unstack_add_benchmark(bench_segment SOURCES bench_segment.cpp LIBS unstack_segment unstack_drivers unstack_driver_pcd)
endif()
if(TARGET unstack_pipeline)
  unstack_add_benchmark(bench_pipeline SOURCES bench_pipeline.cpp LIBS unstack_pipeline unstack_driver_fakenect)
endif()
if(TARGET unstack_classify)
  unstack_add_benchmark(bench_classify SOURCES bench_classify.cpp LIBS unstack_classify)
endif()
if(TARGET unstack_support)  # H3: pair features and the geometric model
  unstack_add_benchmark(bench_features SOURCES bench_features.cpp LIBS unstack_support)
endif()
if(TARGET unstack_target)
  unstack_add_benchmark(bench_target SOURCES bench_target.cpp LIBS unstack_target unstack_synth unstack_segment opencv_imgcodecs opencv_core)
endif()
if(TARGET unstack_pipeline AND TARGET unstack_synth)
  unstack_add_benchmark(bench_replan SOURCES bench_replan.cpp LIBS unstack_pipeline unstack_synth)
endif()
if(TARGET unstack_depth AND TARGET unstack_synth)  # issue 4: the colorization reference
  unstack_add_benchmark(bench_depth_reference SOURCES bench_depth_reference.cpp LIBS unstack_depth unstack_synth)
endif()
if(TARGET unstack_plan)  # H4
  unstack_add_benchmark(bench_plan SOURCES bench_plan.cpp LIBS unstack_plan unstack_support_synth unstack_classify)
endif()
