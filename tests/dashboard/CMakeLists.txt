# The dashboard (docs/dashboard.md): its aggregation on hand-worked cases,
# and the page in headless Chromium against a live stack and its recording.
iac_test(dashboard_board_test SOURCES board_test.cc LIBS iac_dashboard)
add_test(NAME dashboard_browser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_browser_test.sh
                 ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/npm ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties(dashboard_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
