# MCAP library tests (docs/mcap.md).
iac_test(mcap_test
  SOURCES records_test.cc roundtrip_test.cc recovery_test.cc corrupt_test.cc check_test.cc
          summary_test.cc
  LIBS iac_mcap)

# Cross-check with the independent reader @mcap/core from npm: installed into
# the build tree on first run; SKIP (77) only when node or npm is missing.
add_executable(mcap_fixture mcap_fixture_main.cc)
target_link_libraries(mcap_fixture PRIVATE iac_mcap iac_warnings nlohmann_json::nlohmann_json)
add_test(NAME mcap_core_check
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mcap_core_check.sh
          $<TARGET_FILE:mcap_fixture> ${CMAKE_CURRENT_SOURCE_DIR}/check_with_mcap_core.mjs
          ${PROJECT_BINARY_DIR}/npm ${CMAKE_CURRENT_BINARY_DIR}/mcap_core_check)
set_tests_properties(mcap_core_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
