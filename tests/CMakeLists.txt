foreach(module core model cues pf drivers sim pipeline)
  add_subdirectory(${module})
endforeach()
