# hmc_cues is the umbrella target of this folder. Each area of the folder adds its own part
# library in a <area>.cmake file beside this one and links it into the umbrella, so areas build
# and test independently.
add_library(hmc_cues INTERFACE)
file(GLOB hmc_cues_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT hmc_cues_parts)
foreach(part ${hmc_cues_parts})
  include(${part})
endforeach()
