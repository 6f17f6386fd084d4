# The DDS topic types (docs/topics.md), generated with idlc into C, type
# information kept (no -t). The generated code is compiled in a library of its
# own, without iac_warnings' -Werror flags.
idlc_generate(TARGET iac_msgs_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/iac.idl)
add_library(iac_msgs STATIC ${CMAKE_CURRENT_BINARY_DIR}/iac.c)
add_dependencies(iac_msgs iac_msgs_idl_generate)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/iac.c ${CMAKE_CURRENT_BINARY_DIR}/iac.h
                            PROPERTIES GENERATED TRUE)
# Included as "idl/iac.h" from PROJECT_BINARY_DIR.
target_include_directories(iac_msgs PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(iac_msgs PUBLIC CycloneDDS::ddsc)
