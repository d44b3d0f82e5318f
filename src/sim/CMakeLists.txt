# hmc_sim is the umbrella target of this folder. Each area of the folder adds its own part
# library in a <area>.cmake file beside this one and links it into the umbrella, so areas build
# and test independently.
add_library(hmc_sim INTERFACE)
file(GLOB hmc_sim_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT hmc_sim_parts)
foreach(part ${hmc_sim_parts})
  include(${part})
endforeach()
