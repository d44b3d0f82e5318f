# Each area adds its targets in a <area>.cmake file beside this one.
file(GLOB hmc_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT hmc_parts)
foreach(part ${hmc_parts})
  include(${part})
endforeach()
