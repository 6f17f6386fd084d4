add_library(iac_worlds toy_room.cc playground.cc door_room.cc)
target_link_libraries(iac_worlds PUBLIC iac_core PRIVATE iac_warnings)
