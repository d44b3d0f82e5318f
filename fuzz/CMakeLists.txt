# The fuzz targets: each feeds its input bytes to one of the library's real parsers; a crash,
# abort, uncaught exception, sanitizer report or hang is a finding.
#
# With HMC_FUZZ=ON (clang only; tools/fuzz.sh configures such a build) each is a libFuzzer
# executable, run by tools/fuzz.sh on a copy of fuzz/corpus/<name>/. Otherwise, when the tests
# are built, each is linked with replay_main.cc (fuzz_<name>_replay) and ctest runs it as
# Fuzz.<name>: the seed corpus, then a fixed number of seeded mutants (no coverage feedback;
# under the debug-asan preset with ASan and UBSan).

add_custom_target(hmc_fuzzers)

# Mutants each Fuzz.<name> test runs after its corpus.
set(HMC_FUZZ_REPLAY_MUTANTS 3000 CACHE STRING "mutants per fuzz target in ctest's Fuzz.* tests")

# hmc_fuzzer(NAME SOURCES ... DEPS ...): one fuzz target (NAME = fuzz_<corpus folder>).
function(hmc_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  string(REGEX REPLACE "^fuzz_" "" corpus ${name})
  if(HMC_FUZZ)
    set(exe ${name})
  else()
    set(exe ${name}_replay)
    list(APPEND ARG_SOURCES replay_main.cc)
  endif()
  add_executable(${exe} ${ARG_SOURCES})
  target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${exe} PRIVATE ${ARG_DEPS} hmc_warnings)
  add_dependencies(hmc_fuzzers ${exe})
  if(HMC_FUZZ)
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer -Werror)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    add_test(NAME Fuzz.${corpus}
             COMMAND ${exe} --mutants ${HMC_FUZZ_REPLAY_MUTANTS} --seed 1
                     --artifact ${CMAKE_CURRENT_BINARY_DIR}/${exe}.last-input
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    set(timeout 120)
    if(HMC_SANITIZE)
      set(timeout 900)
    endif()
    set_tests_properties(Fuzz.${corpus} PROPERTIES TIMEOUT ${timeout} LABELS fuzz)
  endif()
endfunction()

hmc_fuzzer(fuzz_config SOURCES fuzz_config.cc DEPS hmc_pipeline_tracker hmc_core)
hmc_fuzzer(fuzz_rig SOURCES fuzz_rig.cc DEPS hmc_model hmc_core)
hmc_fuzzer(fuzz_frames_csv SOURCES fuzz_frames_csv.cc DEPS hmc_drivers_recording)
hmc_fuzzer(fuzz_truth_csv SOURCES fuzz_truth_csv.cc DEPS hmc_drivers_recording)
hmc_fuzzer(fuzz_bvh SOURCES fuzz_bvh.cc DEPS hmc_sim_world)
hmc_fuzzer(fuzz_poses_jsonl SOURCES fuzz_poses_jsonl.cc DEPS hmc_pipeline_eval)
hmc_fuzzer(fuzz_ptu_reply SOURCES fuzz_ptu_reply.cc DEPS hmc_drivers_ptu)
hmc_fuzzer(fuzz_pixel_convert SOURCES fuzz_pixel_convert.cc DEPS hmc_drivers_aravis)
