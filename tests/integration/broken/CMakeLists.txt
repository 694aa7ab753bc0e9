# Broken inputs through the real CLI (docs/HARDENING.md, "Broken inputs"), and drivers/pcd's own PCD
# decoder against PCL's reader (PCL is still linked by unstack_segment's baselines).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_broken.cpp)
  unstack_add_gtest(test_broken SOURCES test_broken.cpp LIBS unstack_io unstack_driver_fakenect)
  add_dependencies(test_broken unstack)
  # GCC 12 at -O2 with -fsanitize=address warns -Wmaybe-uninitialized inside libstdc++'s <regex>
  # (std::function moved in _NFA::_M_insert_lookahead): a false positive of the instrumented
  # code, not of this test. Kept a warning, never an error, in the sanitizer build only.
  if(UNSTACK_SANITIZE_ADDRESS OR UNSTACK_SANITIZE_THREAD)
    target_compile_options(test_broken PRIVATE -Wno-error=maybe-uninitialized)
  endif()
endif()

unstack_add_gtest(test_pcd_decoder SOURCES test_pcd_decoder.cpp LIBS unstack_driver_pcd ${PCL_LIBRARIES})
target_include_directories(test_pcd_decoder PRIVATE ${PROJECT_SOURCE_DIR}/drivers/pcd)
target_include_directories(test_pcd_decoder SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_pcd_decoder PRIVATE ${PCL_DEFINITIONS})
