# tools/cli.h: the command-line conventions every tool shares (exit 2, exit codes in --help,
# number checks); hmc_tool links it.
add_library(hmc_tool_cli INTERFACE)
target_include_directories(hmc_tool_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hmc_tool_cli INTERFACE CLI11::CLI11)
# Each area adds its targets in a <area>.cmake file beside this one.
file(GLOB hmc_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT hmc_parts)
foreach(part ${hmc_parts})
  include(${part})
endforeach()
