# The one C++ layer over the Cyclone DDS C API (entities, QoS profiles,
# topics, conversions to the core's types, JSON of samples) ...
add_library(iac_dds dds.cc topics.cc status.cc convert.cc json.cc watch.cc shard_wire.cc pins.cc
            discovery.cc)
target_link_libraries(iac_dds PUBLIC iac_msgs iac_core spdlog::spdlog nlohmann_json::nlohmann_json
                      PRIVATE iac_warnings)

# ... and what the service executables share (command line, signals, the
# Service base with its heartbeat and readiness handshake).
add_library(iac_service service.cc)
target_link_libraries(iac_service PUBLIC iac_dds iac_config CLI11::CLI11 Threads::Threads
                      PRIVATE iac_warnings)
target_compile_definitions(iac_service PRIVATE
  IAC_DEFAULT_DDS_CONFIG="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")

# Serialized samples: raw CDR readers/writers and decoding, with
# idl/iac.idl compiled in as the recordings' omgidl schema.
file(READ ${PROJECT_SOURCE_DIR}/idl/iac.idl IAC_STACK_IDL_TEXT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/iac.idl)
configure_file(raw_idl.cc.in ${CMAKE_CURRENT_BINARY_DIR}/raw_idl.cc @ONLY)
add_library(iac_dds_raw raw.cc recording_idl.cc stack_end.cc ${CMAKE_CURRENT_BINARY_DIR}/raw_idl.cc)
target_link_libraries(iac_dds_raw PUBLIC iac_dds PRIVATE iac_warnings)
