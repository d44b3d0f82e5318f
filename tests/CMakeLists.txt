foreach(module core model cues pf drivers sim pipeline deploy)
  add_subdirectory(${module})
endforeach()
