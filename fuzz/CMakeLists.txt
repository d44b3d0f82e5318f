# libFuzzer targets (HMC_FUZZ=ON, clang only): each feeds its input bytes to one of the library's
# real parsers; a crash, abort, sanitizer report or hang is a finding. tools/fuzz.sh configures
# a build with this option, builds the targets and runs each on a copy of fuzz/corpus/<name>/.

add_custom_target(hmc_fuzzers)

# hmc_fuzzer(NAME SOURCES ... DEPS ...): one libFuzzer executable.
function(hmc_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} hmc_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer -Werror)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(hmc_fuzzers ${name})
endfunction()

hmc_fuzzer(fuzz_config SOURCES fuzz_config.cc DEPS hmc_pipeline_tracker hmc_core)
hmc_fuzzer(fuzz_rig SOURCES fuzz_rig.cc DEPS hmc_model hmc_core)
hmc_fuzzer(fuzz_frames_csv SOURCES fuzz_frames_csv.cc DEPS hmc_drivers_recording)
hmc_fuzzer(fuzz_truth_csv SOURCES fuzz_truth_csv.cc DEPS hmc_drivers_recording)
hmc_fuzzer(fuzz_bvh SOURCES fuzz_bvh.cc DEPS hmc_sim_world)
hmc_fuzzer(fuzz_poses_jsonl SOURCES fuzz_poses_jsonl.cc DEPS hmc_pipeline_eval)
hmc_fuzzer(fuzz_ptu_reply SOURCES fuzz_ptu_reply.cc DEPS hmc_drivers_ptu)
hmc_fuzzer(fuzz_pixel_convert SOURCES fuzz_pixel_convert.cc DEPS hmc_drivers_aravis)
