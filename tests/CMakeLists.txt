foreach(module core model cues pf drivers sim pipeline tools deploy)
  add_subdirectory(${module})
endforeach()
