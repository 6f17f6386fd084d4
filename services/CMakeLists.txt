add_subdirectory(runner)
add_subdirectory(experiments)
# The DDS services (DESIGN §4): one library per service, that tests can
# drive, and a thin main.cc around it.
foreach(svc world_bridge predictor assessor selector recorder)
  string(REPLACE "_" "-" exe "iac-${svc}")
  add_library(iac_svc_${svc} ${svc}/${svc}.cc)
  target_link_libraries(iac_svc_${svc} PUBLIC iac_service PRIVATE iac_warnings)
  add_executable(${exe} ${svc}/main.cc)
  target_link_libraries(${exe} PRIVATE iac_svc_${svc} iac_warnings)
endforeach()
target_link_libraries(iac_svc_world_bridge PUBLIC iac_worlds)

# The robot client library and its example program (remote robots, docs/deploy.md).
add_library(iac_robot_client robot/robot_client.cc)
target_link_libraries(iac_robot_client PUBLIC iac_svc_world_bridge PRIVATE iac_warnings)
add_executable(iac-robot-example robot/example_robot.cc)
target_link_libraries(iac-robot-example PRIVATE iac_robot_client iac_warnings)
