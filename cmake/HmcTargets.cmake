# Warning flags and helpers shared by every hmc target.
add_library(hmc_warnings INTERFACE)
target_compile_options(hmc_warnings INTERFACE -Wall -Wextra -Werror -Wno-deprecated-enum-enum-conversion)
if(HMC_SANITIZE)
  # No vptr check: oneTBB's flow graph header downcasts its own task objects in a way the check
  # rejects ("forward_task_bypass ... invalid vptr"), which stops every graph run; the other
  # UBSan checks and ASan stay fatal.
  target_compile_options(hmc_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr
                                                -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(hmc_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr)
endif()
if(HMC_FUZZ)
  # Coverage-guided fuzzing (fuzz/, tools/fuzz.sh): every hmc library is instrumented for
  # libFuzzer and built with ASan + UBSan; the fuzz targets themselves link -fsanitize=fuzzer.
  # No vptr check, as for HMC_SANITIZE. Clang-only warnings in existing sources stay warnings.
  target_compile_options(hmc_warnings INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                -fno-sanitize=vptr -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined -Wno-error)
  target_link_options(hmc_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# hmc_library(NAME SOURCES ... DEPS ...): a library target for one src/ folder.
function(hmc_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE hmc_warnings)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# hmc_test(NAME SOURCES ... DEPS ... [TIMEOUT s] [LABELS ...] [SERIAL]): a gtest executable
# registered with CTest. Tests run from the source tree root so relative paths to config/ work.
# SERIAL tests measure real-time behaviour (live cameras at frame rate) and run alone, so a
# parallel test's CPU load cannot starve them.
function(hmc_test name)
  cmake_parse_arguments(ARG "SERIAL" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main
                                        hmc_warnings)
  target_compile_definitions(${name} PRIVATE HMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             HMC_BINARY_DIR="${CMAKE_BINARY_DIR}"
                                             HMC_DEFAULT_DATA_DIR="${HMC_DATA_DIR}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  if(HMC_SANITIZE)
    # Unoptimised, instrumented code runs tens of times slower (the eval tool's grid: 4 s in
    # Release, over 3 min under ASan).
    math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * 6")
  endif()
  set(properties TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    list(APPEND properties LABELS "${ARG_LABELS}")
  endif()
  if(ARG_SERIAL)
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} PROPERTIES ${properties}
                       DISCOVERY_TIMEOUT 60)
endfunction()

# hmc_tool(NAME SOURCES ... DEPS ...): a thin executable in tools/, installed to bin/.
function(hmc_tool name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} hmc_tool_cli hmc_warnings)
  target_compile_definitions(${name} PRIVATE HMC_SOURCE_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config"
                                             HMC_DEFAULT_DATA_DIR="${HMC_DATA_DIR}")
  # Every tool is user-facing: bin/ of the prefix, /usr/bin in the package.
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# hmc_bench(NAME SOURCES ... DEPS ...): a Google Benchmark executable.
function(hmc_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark hmc_warnings)
  target_compile_definitions(${name} PRIVATE HMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()
