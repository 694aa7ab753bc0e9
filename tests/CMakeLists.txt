find_package(GTest REQUIRED)
include(GoogleTest)

set(UNSTACK_REAL_DATA_DIR "${UNSTACK_SHARED_DIR}/data/real" CACHE PATH
    "The shared real Kinect captures (tests that need them skip when absent)")

# unstack_add_gtest(NAME SOURCES a.cpp b.cpp LIBS unstack_x ...)
# Every test gets a timeout; the test binaries know where the shared data, the bundled config and
# the `unstack` executable are.
function(unstack_add_gtest name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gmock GTest::gtest_main unstack_warnings
                        unstack_testing ${T_LIBS})
  gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 120
                       PROPERTIES TIMEOUT ${T_TIMEOUT}
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

add_library(unstack_testing INTERFACE)
target_include_directories(unstack_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(unstack_testing INTERFACE
  UNSTACK_REAL_DATA_DIR="${UNSTACK_REAL_DATA_DIR}"
  UNSTACK_CONFIG_DIR="${UNSTACK_SOURCE_CONFIG_DIR}"
  UNSTACK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  UNSTACK_EXE="$<TARGET_FILE:unstack>")

# Tests mirror the modules: tests/unit/<module>/, tests/integration/<area>/, tests/bench/.
file(GLOB unstack_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*
     ${CMAKE_CURRENT_SOURCE_DIR}/integration/*)
list(SORT unstack_test_dirs)
foreach(dir IN LISTS unstack_test_dirs)
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(UNSTACK_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
