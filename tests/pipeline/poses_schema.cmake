# hmc-track's poses.jsonl lines and UDP datagrams validate against docs/schema/poses.schema.json
# (python3-jsonschema, Debian's, hence /usr/bin/python3 and not whatever python3 is first).
add_test(NAME pipeline_poses_schema_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/poses_schema_test.py
          $<TARGET_FILE:hmc-synth> $<TARGET_FILE:hmc-track> ${CMAKE_SOURCE_DIR})
set_tests_properties(pipeline_poses_schema_test PROPERTIES TIMEOUT 300)
