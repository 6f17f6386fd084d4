# MCAP files (docs/mcap.md): writer, reader, recovery, info.
find_package(zstd CONFIG REQUIRED)
add_library(iac_mcap crc32.cc records.cc io.cc compression.cc writer.cc check.cc reader.cc)
target_link_libraries(iac_mcap PRIVATE zstd::libzstd_shared iac_warnings)
