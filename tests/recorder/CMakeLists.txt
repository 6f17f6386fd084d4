# The MCAP recorder and iac-tool as processes (docs/mcap.md, docs/tools.md).
iac_test(recorder_test SOURCES recorder_test.cc ../integration/stack.cc
         LIBS iac_service iac_runner iac_dds_raw iac_mcap)
add_dependencies(recorder_test iac-recorder iac-tool)
target_compile_definitions(recorder_test PRIVATE
  IAC_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml"
  IAC_WORLD_BRIDGE_EXE="$<TARGET_FILE:iac-world-bridge>"
  IAC_PREDICTOR_EXE="$<TARGET_FILE:iac-predictor>"
  IAC_ASSESSOR_EXE="$<TARGET_FILE:iac-assessor>"
  IAC_SELECTOR_EXE="$<TARGET_FILE:iac-selector>"
  IAC_RECORDER_EXE="$<TARGET_FILE:iac-recorder>"
  IAC_TOOL_EXE="$<TARGET_FILE:iac-tool>")

# The whole stack recorded, read by @mcap/core and @foxglove/cdr (npm), its
# runner-layout export against iac-run, and a replay into a fresh predictor
# and assessor. SKIP (77) only when node or npm is missing.
add_test(NAME recorder_stack_check
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stack_recording_check.sh
          ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/npm ${CMAKE_CURRENT_BINARY_DIR}/stack_check)
set_tests_properties(recorder_stack_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

# The recorder's option checks and split rule, without DDS.
iac_test(recorder_options_test SOURCES recorder_options_test.cc LIBS iac_svc_recorder)
