# hmc_pipeline is the umbrella target of this folder. Each area of the folder adds its own part
# library in a <area>.cmake file beside this one and links it into the umbrella, so areas build
# and test independently.
add_library(hmc_pipeline INTERFACE)
file(GLOB hmc_pipeline_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT hmc_pipeline_parts)
foreach(part ${hmc_pipeline_parts})
  include(${part})
endforeach()
