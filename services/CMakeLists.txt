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

# iac-tool (docs/tools.md): info, doctor, cat, echo, top, replay, export, status.
add_library(iac_tools tools/tools.cc tools/top.cc tools/runner_layout.cc tools/status.cc
            tools/doctor.cc)
target_link_libraries(iac_tools PUBLIC iac_service iac_dds_raw iac_mcap iac_runner PRIVATE iac_warnings)
add_executable(iac-tool tools/main.cc)
target_link_libraries(iac-tool PRIVATE iac_tools iac_warnings)

# The robot client library and its example program (remote robots, docs/deploy.md).
add_library(iac_robot_client robot/robot_client.cc)
target_link_libraries(iac_robot_client PUBLIC iac_svc_world_bridge PRIVATE iac_warnings)
add_executable(iac-robot-example robot/example_robot.cc)
target_link_libraries(iac-robot-example PRIVATE iac_robot_client iac_warnings)

# The Foxglove WebSocket bridge, an observer of the run (docs/foxglove.md).
add_subdirectory(foxglove_bridge)
