add_subdirectory(iac)
add_subdirectory(worlds)
add_subdirectory(config)
add_subdirectory(snapshot)
add_subdirectory(runner)
add_subdirectory(analysis)
# The DDS layer (docs/architecture.md): GLOBAL so that services/ and tests/ see the
# imported Cyclone targets too.
find_package(CycloneDDS REQUIRED GLOBAL)
add_subdirectory(${PROJECT_SOURCE_DIR}/idl ${PROJECT_BINARY_DIR}/idl)
add_subdirectory(dds)
add_subdirectory(mcap)
