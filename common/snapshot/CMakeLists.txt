# Predictor snapshots (docs/snapshot.md): the protobuf schema, the file
# format (magic, version, a zstd frame with its checksum) and its atomic
# writing. The generated code is compiled apart, as common/config's.
find_package(zstd CONFIG REQUIRED)
add_library(iac_snapshot_proto STATIC snapshot.proto)
protobuf_generate(TARGET iac_snapshot_proto LANGUAGE cpp)
target_include_directories(iac_snapshot_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(iac_snapshot_proto PUBLIC protobuf::libprotobuf)

add_library(iac_snapshot snapshot.cc writer.cc)
target_link_libraries(iac_snapshot PUBLIC iac_core Threads::Threads PRIVATE iac_snapshot_proto zstd::libzstd_shared iac_warnings)
