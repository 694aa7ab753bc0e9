# Each subcommand is src/cli/cmd_<name>.cpp and registers itself (command.hpp): adding one needs no
# edit elsewhere, only the module libraries it uses below.
file(GLOB unstack_cli_commands CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(unstack main.cpp common.cpp view_options.cpp pipeline_options.cpp pipeline_view.cpp ${unstack_cli_commands})
target_include_directories(unstack PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(unstack PRIVATE unstack_warnings CLI11::CLI11 nlohmann_json::nlohmann_json
                      unstack_core unstack_geometry unstack_io unstack_drivers
                      unstack_driver_fakenect)
foreach(optional_module IN ITEMS unstack_support unstack_synth unstack_depth unstack_segment unstack_classify
                                 unstack_track unstack_pipeline unstack_driver_freenect
                                 unstack_viz)
  if(TARGET ${optional_module})
    target_link_libraries(unstack PRIVATE ${optional_module})
  endif()
endforeach()
target_link_libraries(unstack PRIVATE $<TARGET_NAME_IF_EXISTS:unstack_target>)  # issue 6, guarded
# The executable sits at the top of the build tree, where the README's commands call it.
set_target_properties(unstack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(TARGET unstack_plan)  # H4: unstack plan / unstack eval
  target_link_libraries(unstack PRIVATE unstack_plan unstack_support_synth)
endif()
