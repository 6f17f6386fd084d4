# The Foxglove bridge (docs/foxglove.md): its protocol pieces without a
# socket, and the live stack through @foxglove/ws-protocol's client (npm).
iac_test(foxglove_protocol_test SOURCES protocol_test.cc LIBS iac_foxglove_ws)
# A real lockstep stack with the bridge, Foxglove's client and a slow one
# (docs/foxglove.md, "Verification"). SKIP (77) only when node or npm is missing.
add_test(NAME foxglove_bridge_stack
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bridge_stack_check.sh
          ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/npm ${CMAKE_CURRENT_BINARY_DIR}/bridge_check)
set_tests_properties(foxglove_bridge_stack PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)
# Each tool instance (the bridge, another observer) pins a slot of its own.
iac_test(foxglove_tool_slots_test SOURCES tool_slots_test.cc LIBS iac_dds)
target_compile_definitions(foxglove_tool_slots_test PRIVATE
  IAC_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
