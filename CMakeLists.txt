cmake_minimum_required(VERSION 3.22)
# C is enabled because Debian's PCL config pulls in VTK, whose targets name MPI::MPI_C
# (see ../shared/docs/KINECT.md, "PCL 1.13: pitfalls").
project(unstack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(UNSTACK_WERROR "Treat warnings as errors" OFF)
option(UNSTACK_SANITIZE_ADDRESS "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(UNSTACK_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)
option(UNSTACK_BUILD_TESTS "Build the tests" ON)
option(UNSTACK_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(UNSTACK_BUILD_TOOLS "Build the hand-run evaluation tools in tests/ (synth_compare, target_eval)" ON)
option(UNSTACK_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang; instruments all code)" OFF)

add_library(unstack_warnings INTERFACE)
target_compile_options(unstack_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${UNSTACK_WERROR}>:-Werror>)

# Under AddressSanitizer, Eigen stops assuming that malloc returns 16-byte aligned blocks (Memory.h
# tests __SANITIZE_ADDRESS__) and allocates its aligned blocks by hand: malloc + offset, freed
# by handmade_aligned_free. Debian's PCL was built without ASan, so it frees such blocks with
# plain free(). Where a PCL library calls a template instantiated in our code (symbol
# interposition: std::vector<pcl::PointXYZRGBA, aligned_allocator>::_M_default_append inside
# OrganizedMultiPlaneSegmentation::segmentAndRefine) and then frees the block itself, ASan
# reports "attempting free on address which was not malloc()-ed" (unstack eval-segment, PCL
# planes baseline). ASan's malloc keeps C's guarantee (aligned for max_align_t: 16 bytes on
# x86-64, Eigen's alignment here, no AVX), so the assumption Debian's libraries were built with
# holds: say so, and both sides agree on how a block is freed.
macro(unstack_eigen_malloc_as_debian)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endmacro()

if(UNSTACK_SANITIZE_ADDRESS AND UNSTACK_SANITIZE_THREAD)
  message(FATAL_ERROR "UNSTACK_SANITIZE_ADDRESS and UNSTACK_SANITIZE_THREAD exclude each other")
endif()
if(UNSTACK_SANITIZE_ADDRESS)
  # -fno-sanitize=vptr: oneTBB's flow graph frees its tasks through a downcast in its headers
  # (destruct_and_deallocate, _flow_graph_impl.h) that the vptr check reports as "invalid vptr"
  # on every run of the graph (Debian's libtbb is not instrumented); a vptr_check suppression
  # does not catch it. Every other UBSan check stays on and fatal.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  unstack_eigen_malloc_as_debian()
endif()
if(UNSTACK_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(UNSTACK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UNSTACK_BUILD_FUZZERS needs clang (libFuzzer): use the preset `fuzz`")
  endif()
  # Every library gets coverage instrumentation and the sanitizers; the fuzz executables add
  # libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  unstack_eigen_malloc_as_debian()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d ml)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET libfreenect)
find_package(MPI COMPONENTS C)
find_package(PCL 1.10 REQUIRED COMPONENTS common io)

# Where the bundled configuration lives when running from the build tree.
set(UNSTACK_SOURCE_CONFIG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/config")
set(UNSTACK_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared")

add_subdirectory(src)
add_subdirectory(drivers)
add_subdirectory(src/cli)

if(UNSTACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UNSTACK_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
