add_subdirectory(runner)
add_subdirectory(experiments)
# The DDS services (docs/architecture.md): one library per service, that tests can
# drive, and a thin main.cc around it.
foreach(svc world_bridge predictor assessor selector recorder)
  string(REPLACE "_" "-" exe "iac-${svc}")
  add_library(iac_svc_${svc} ${svc}/${svc}.cc)
  target_link_libraries(iac_svc_${svc} PUBLIC iac_service PRIVATE iac_warnings)
  add_executable(${exe} ${svc}/main.cc)
  target_link_libraries(${exe} PRIVATE iac_svc_${svc} iac_warnings)
endforeach()
target_link_libraries(iac_svc_world_bridge PUBLIC iac_worlds)
# A restarted service rebuilds its state from the recording (docs/distribution.md).
add_library(iac_recovery recovery/recorded.cc)
target_link_libraries(iac_recovery PUBLIC iac_dds_raw iac_mcap PRIVATE iac_warnings)
target_link_libraries(iac_svc_predictor PUBLIC iac_recovery)
target_link_libraries(iac_svc_assessor PUBLIC iac_recovery)
target_link_libraries(iac_svc_world_bridge PUBLIC iac_recovery)
target_sources(iac_svc_selector PRIVATE selector/resume.cc)
target_sources(iac_svc_predictor PRIVATE predictor/membership.cc predictor/snapshots.cc)
target_link_libraries(iac_svc_predictor PUBLIC iac_snapshot)

# The recorder writes MCAP from serialized samples; it also knows ddsperf's
# data type (services/recorder/ddsperf.idl) for deploy/bench-recorder.
idlc_generate(TARGET iac_ddsperf_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/recorder/ddsperf.idl)
add_library(iac_ddsperf_msgs STATIC ${CMAKE_CURRENT_BINARY_DIR}/ddsperf.c)
add_dependencies(iac_ddsperf_msgs iac_ddsperf_idl_generate)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/ddsperf.c ${CMAKE_CURRENT_BINARY_DIR}/ddsperf.h
                            PROPERTIES GENERATED TRUE)
target_link_libraries(iac_ddsperf_msgs PUBLIC CycloneDDS::ddsc)
target_sources(iac_svc_recorder PRIVATE recorder/space_reserve.cc)
target_link_libraries(iac_svc_recorder PUBLIC iac_dds_raw iac_mcap iac_ddsperf_msgs)

# iac-tool (docs/tools.md): info, doctor, cat, echo, top, replay, export, status, list, hz,
# filter, merge.
add_library(iac_tools tools/tools.cc tools/top.cc tools/runner_layout.cc tools/status.cc
            tools/doctor.cc tools/edit.cc tools/live.cc)
target_link_libraries(iac_tools PUBLIC iac_service iac_dds_raw iac_mcap iac_runner PRIVATE iac_warnings)
add_executable(iac-tool tools/main.cc)
target_link_libraries(iac-tool PRIVATE iac_tools iac_warnings)

# The robot client library, its example program and the robot SDK package
# (remote robots, docs/robots.md).
add_subdirectory(robot)

# iac-dashboard (docs/dashboard.md): the run as a web page, live or from a
# recording; cpp-httplib and Chart.js from Debian. The page's files are copied
# beside the executable (dashboard-web/), where it looks for them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(iac_dashboard dashboard/series.cc dashboard/board.cc dashboard/board_json.cc
            dashboard/sources.cc)
target_link_libraries(iac_dashboard PUBLIC iac_tools iac_analysis PRIVATE iac_warnings)
add_executable(iac-dashboard dashboard/main.cc)
target_link_libraries(iac-dashboard PRIVATE iac_dashboard PkgConfig::HTTPLIB iac_warnings)
file(GLOB IAC_DASHBOARD_WEB CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/web/*)
add_custom_target(iac_dashboard_web ALL
                  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/web
                          ${CMAKE_CURRENT_BINARY_DIR}/dashboard-web
                  DEPENDS ${IAC_DASHBOARD_WEB})
add_dependencies(iac-dashboard iac_dashboard_web)

# The Foxglove WebSocket bridge, an observer of the run (docs/foxglove.md).
add_subdirectory(foxglove_bridge)
