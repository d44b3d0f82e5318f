# ctest: docs/config.md is what `hmc-track --print-config --format markdown` writes from the
# config structs now; otherwise fails with the diff and the command that regenerates it.
#   cmake -DTRACK=<hmc-track> -DSOURCE_DIR=<repository> -DWORK_DIR=<scratch> -P cmake/check-config-md.cmake
# (run by the ctest pipeline_config_md_current, tests/pipeline/config_doc.cmake)
file(RELATIVE_PATH track ${SOURCE_DIR} ${TRACK})
set(regenerate "${track} --print-config --format markdown > docs/config.md")
execute_process(COMMAND ${TRACK} --print-config --format markdown
                OUTPUT_FILE ${WORK_DIR}/config.md.printed ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "hmc-track --print-config failed (exit ${rc}): ${err}")
endif()
set(doc ${SOURCE_DIR}/docs/config.md)
if(NOT EXISTS ${doc})
  message(FATAL_ERROR "docs/config.md is missing. Generate it from the repository root with\n"
                      "  ${regenerate}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${doc} ${WORK_DIR}/config.md.printed
                RESULT_VARIABLE differs)
if(differs)
  message("docs/config.md differs from what hmc-track prints now (- docs/config.md, + now):")
  execute_process(COMMAND diff -u --label docs/config.md --label "hmc-track --print-config"
                          ${doc} ${WORK_DIR}/config.md.printed
                  COMMAND head -n 80)
  message(FATAL_ERROR
          "docs/config.md is stale: a key, default, range or doc line of the config structs "
          "changed. Regenerate it from the repository root with\n  ${regenerate}\nand commit it.")
endif()
