# libFuzzer targets, one per parser (docs/HARDENING.md). Built only with UNSTACK_BUILD_FUZZERS
# (preset `fuzz`); the top level has already instrumented every library for coverage and ASan+UBSan.
# Run them with scripts/fuzz.sh.
add_custom_target(unstack_fuzzers)

function(unstack_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE unstack_warnings ${F_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(unstack_fuzzers ${name})
endfunction()

unstack_add_fuzzer(fuzz_pnm LIBS unstack_io)
unstack_add_fuzzer(fuzz_dump_name LIBS unstack_driver_fakenect)
unstack_add_fuzzer(fuzz_fakenect LIBS unstack_driver_fakenect)
unstack_add_fuzzer(fuzz_tum LIBS unstack_driver_tum)
unstack_add_fuzzer(fuzz_pcd LIBS unstack_driver_pcd)
unstack_add_fuzzer(fuzz_calibration LIBS unstack_core)
unstack_add_fuzzer(fuzz_relations LIBS unstack_support)
