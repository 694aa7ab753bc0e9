# One folder per source kind, each a library `unstack_driver_<kind>` implementing
# include/unstack/io/source.hpp. Driver-specific headers (libfreenect, PCL) stay inside the folder.
file(GLOB unstack_drivers LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT unstack_drivers)
foreach(driver IN LISTS unstack_drivers)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${driver}/CMakeLists.txt)
    add_subdirectory(${driver})
  endif()
endforeach()

# open_recording(): the one place that knows every file-based source.
add_library(unstack_drivers open_recording.cpp)
target_link_libraries(unstack_drivers PUBLIC unstack_io PRIVATE unstack_warnings
                      unstack_driver_fakenect unstack_driver_nyu unstack_driver_tum unstack_driver_pcd)
if(TARGET unstack_synth)
  target_link_libraries(unstack_drivers PRIVATE unstack_synth)
  target_compile_definitions(unstack_drivers PRIVATE UNSTACK_HAVE_SYNTH=1)
endif()
