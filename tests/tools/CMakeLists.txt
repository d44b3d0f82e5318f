# Every tool as a program: the command-line conventions of tools/cli.h (exit 2 for a bad
# command line, exit codes in --help, numbers checked as numbers) and the files they are named.
set(hmc_cli_tools hmc-calib hmc-devices hmc-eval hmc-fake-rig hmc-learn-skin hmc-oracle hmc-ptu
                  hmc-ptu-sim hmc-score-live hmc-synth hmc-track)
hmc_test(tools_cli_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tools_cli_test.cc
  DEPS hmc_sim_ptu
  TIMEOUT 120)
foreach(tool ${hmc_cli_tools})
  if(TARGET ${tool})
    add_dependencies(tools_cli_test ${tool})
  endif()
endforeach()
# Tools as programs on a recording hmc-synth makes, their outputs checked against figures the
# test computes.
hmc_test(tools_programs_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tools_programs_test.cc
  DEPS hmc_cues_skin hmc_pipeline_tracker hmc_drivers_recording hmc_model opencv_imgcodecs
       opencv_imgproc nlohmann_json::nlohmann_json
  TIMEOUT 120)
foreach(tool hmc-synth hmc-learn-skin hmc-score-live hmc-track hmc-oracle)
  if(TARGET ${tool})
    add_dependencies(tools_programs_test ${tool})
  endif()
endforeach()
# The table of bad inputs across the eleven tools (tools/bad-inputs.py): every case must end in
# an error naming its culprit; about 50 s on a loaded 2-core machine, the cases 2 at a time.
add_test(NAME tools_bad_inputs
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/bad-inputs.py --build ${CMAKE_BINARY_DIR}
          --timeout 120)
set_tests_properties(tools_bad_inputs PROPERTIES TIMEOUT 600 LABELS bad-inputs PROCESSORS 2)
# tools/soak-replay.sh on 2000 frames of a tiny recording it makes (about 10 s, two threads).
add_test(NAME tools_soak_replay
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_replay_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(tools_soak_replay PROPERTIES TIMEOUT 300 PROCESSORS 2)
