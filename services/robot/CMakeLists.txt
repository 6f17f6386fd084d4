# The robot client library (docs/architecture.md, "Remote robots") and
# iac-robot-example, the toy room served as a robot.
add_library(iac_robot_client robot_client.cc)
target_link_libraries(iac_robot_client PUBLIC iac_svc_world_bridge PRIVATE iac_warnings)
target_include_directories(iac_robot_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_executable(iac-robot-example example_robot.cc)
target_link_libraries(iac-robot-example PRIVATE iac_robot_client iac_warnings)
# Beside the services, where the tests and scripts find it.
set_target_properties(iac-robot-example PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/services)

# The robot SDK (docs/robots.md): `cmake --install BUILD --component robot`
# installs one self-contained static library, libiac_robot.a (the client
# library and every static library of this project it needs: the world
# bridge, the DDS layer, the generated IDL types, the config, ...), its
# headers under include/iac_robot, the CMake package iac_robot (exported
# target iac::robot) and iac_robot.pc. The headers are plain C++20; the
# library's link dependencies are the shared libraries below, which the
# package finds with find_dependency.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(${CMAKE_CURRENT_SOURCE_DIR}/sdk/closure.cmake)
find_package(zstd CONFIG REQUIRED)  # as common/mcap, whose targets are not seen here

# The imported libraries the SDK's users link (every non-header-only library
# of the closure; iac_sdk_closure fails naming one that is missing here).
set(IAC_ROBOT_LINKS CycloneDDS::ddsc spdlog::spdlog protobuf::libprotobuf zstd::libzstd_shared
                    Threads::Threads)
iac_sdk_closure(iac_robot_client "${IAC_ROBOT_LINKS}" IAC_ROBOT_STATIC)

set(IAC_ROBOT_OBJECTS "")
foreach(lib ${IAC_ROBOT_STATIC})
  list(APPEND IAC_ROBOT_OBJECTS $<TARGET_OBJECTS:${lib}>)
endforeach()
add_library(iac_robot STATIC ${IAC_ROBOT_OBJECTS})
add_dependencies(iac_robot ${IAC_ROBOT_STATIC})
set_target_properties(iac_robot PROPERTIES EXPORT_NAME robot LINKER_LANGUAGE CXX)
add_library(iac::robot ALIAS iac_robot)
target_compile_features(iac_robot INTERFACE cxx_std_20)
target_link_libraries(iac_robot INTERFACE ${IAC_ROBOT_LINKS})
# The public headers: iac/robot.h and what it includes, project-relative.
target_sources(iac_robot PUBLIC FILE_SET umbrella TYPE HEADERS
  BASE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/include FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/iac/robot.h)
target_sources(iac_robot PUBLIC FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR}
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/robot_client.h
        ${PROJECT_SOURCE_DIR}/common/config/config.h
        ${PROJECT_SOURCE_DIR}/common/iac/params.h
        ${PROJECT_SOURCE_DIR}/common/iac/rng.h
        ${PROJECT_SOURCE_DIR}/common/iac/spec.h
        ${PROJECT_SOURCE_DIR}/common/worlds/door_room.h
        ${PROJECT_SOURCE_DIR}/common/worlds/playground.h
        ${PROJECT_SOURCE_DIR}/common/worlds/toy_room.h
        ${PROJECT_SOURCE_DIR}/common/worlds/world.h)

set(IAC_ROBOT_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/iac_robot)
set(IAC_ROBOT_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/iac_robot)
set(IAC_ROBOT_DATADIR ${CMAKE_INSTALL_DATADIR}/iac_robot)
install(TARGETS iac_robot EXPORT iac_robotTargets COMPONENT robot
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        FILE_SET umbrella DESTINATION ${IAC_ROBOT_INCLUDEDIR}
        FILE_SET HEADERS DESTINATION ${IAC_ROBOT_INCLUDEDIR})
install(EXPORT iac_robotTargets NAMESPACE iac:: DESTINATION ${IAC_ROBOT_CMAKEDIR}
        COMPONENT robot)
configure_package_config_file(sdk/iac_robotConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/iac_robotConfig.cmake INSTALL_DESTINATION ${IAC_ROBOT_CMAKEDIR}
  PATH_VARS IAC_ROBOT_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/iac_robotConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/iac_robotConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/iac_robotConfigVersion.cmake
        DESTINATION ${IAC_ROBOT_CMAKEDIR} COMPONENT robot)

# iac_robot.pc, relocatable: its prefix is found from the file's own place.
file(RELATIVE_PATH IAC_ROBOT_PC_TO_PREFIX
     /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
string(REGEX REPLACE "/$" "" IAC_ROBOT_PC_TO_PREFIX "${IAC_ROBOT_PC_TO_PREFIX}")
configure_file(sdk/iac_robot.pc.in ${CMAKE_CURRENT_BINARY_DIR}/iac_robot.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/iac_robot.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT robot)

# What a robot's computer needs besides the library: the Cyclone XML
# template for a remote host, the loopback XML, and the template robot.
install(FILES ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-remote.xml.in
              ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml
        DESTINATION ${IAC_ROBOT_DATADIR} COMPONENT robot)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/robot DESTINATION ${IAC_ROBOT_DATADIR}/examples
        COMPONENT robot)
