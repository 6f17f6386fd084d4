# The experiment configuration (docs/configuration.md): the protobuf schema and its JSON
# reader, validator and writer. docs/configuration.md documents the fields.

# The generated code, compiled apart: it does not pass iac_warnings' flags.
# protoc runs with -I on this directory, so the header lands in
# ${CMAKE_CURRENT_BINARY_DIR} and is included as "common/config/experiment.pb.h"
# from PROJECT_BINARY_DIR.
add_library(iac_config_proto STATIC experiment.proto)
protobuf_generate(TARGET iac_config_proto LANGUAGE cpp)
target_include_directories(iac_config_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(iac_config_proto PUBLIC protobuf::libprotobuf)

add_library(iac_config config.cc)
target_link_libraries(iac_config
  PUBLIC iac_core iac_worlds protobuf::libprotobuf nlohmann_json::nlohmann_json
         iac_config_proto
  PRIVATE iac_warnings)
