# One folder per module, each a library `unstack_<module>` with its public headers in
# include/unstack/<module>/. Modules are discovered, so adding one needs no edit here; the CLI
# (src/cli) links whichever it uses and is added last, from the top level, once every target exists.
file(GLOB unstack_modules LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT unstack_modules)
foreach(module IN LISTS unstack_modules)
  if(NOT module STREQUAL "cli" AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
