find_package(GTest REQUIRED)
include(GoogleTest)

set(UNSTACK_REAL_DATA_DIR "${UNSTACK_SHARED_DIR}/data/real" CACHE PATH
    "The shared real Kinect captures (tests that need them skip when absent)")

# How many times slower than Release this build's code runs (a whole number, 1 for Release; the
# asan and tsan presets set it). Every test's CTest TIMEOUT is multiplied by it and every test runs
# with UNSTACK_TEST_TIME_SCALE set to it, which scales the tests' own time bounds
# (tests/test_support.hpp, time_scale(); docs/HARDENING.md, "Sanitizers").
set(UNSTACK_TEST_TIME_SCALE 1 CACHE STRING
    "Factor for every test time bound and CTest timeout (sanitizer builds: > 1)")
if(NOT UNSTACK_TEST_TIME_SCALE MATCHES "^[1-9][0-9]*$")
  message(FATAL_ERROR "UNSTACK_TEST_TIME_SCALE must be a whole number >= 1, not '${UNSTACK_TEST_TIME_SCALE}'")
endif()

# unstack_add_gtest(NAME SOURCES a.cpp b.cpp LIBS unstack_x ...)
# Every test gets a timeout (TIMEOUT, default 300 s, times UNSTACK_TEST_TIME_SCALE); the test
# binaries know where the shared data, the bundled config and the `unstack` executable are.
# unstack_add_gtest(NAME SOURCES ... [LIBS ...] [TIMEOUT S] [SERIAL]): SERIAL runs the program's
# tests alone (ctest's RUN_SERIAL), for a claim that holds only on a quiet machine.
function(unstack_add_gtest name)
  cmake_parse_arguments(T "SERIAL" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  math(EXPR T_TIMEOUT "${T_TIMEOUT} * ${UNSTACK_TEST_TIME_SCALE}")
  math(EXPR discovery "120 * ${UNSTACK_TEST_TIME_SCALE}")
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gmock GTest::gtest_main unstack_warnings
                        unstack_testing ${T_LIBS})
  set(serial FALSE)
  if(T_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT ${discovery}
                       PROPERTIES TIMEOUT ${T_TIMEOUT}
                                  ENVIRONMENT "UNSTACK_TEST_TIME_SCALE=${UNSTACK_TEST_TIME_SCALE}"
                                  RUN_SERIAL ${serial}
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
