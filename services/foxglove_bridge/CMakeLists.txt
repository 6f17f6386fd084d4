# iac-foxglove-bridge (docs/foxglove.md). Debian's websocketpp 0.8 builds as
# C++17 only, so the protocol and the WebSocket server are a C++17 library
# (standalone asio, no Boost); the DDS side is C++20 like the other services.
add_library(iac_foxglove_ws STATIC protocol.cc ws_server.cc)
set_target_properties(iac_foxglove_ws PROPERTIES CXX_STANDARD 17)
target_compile_definitions(iac_foxglove_ws PRIVATE ASIO_STANDALONE)
target_link_libraries(iac_foxglove_ws PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog
                      Threads::Threads PRIVATE iac_warnings)

add_library(iac_svc_foxglove_bridge bridge.cc)
target_link_libraries(iac_svc_foxglove_bridge PUBLIC iac_service iac_dds_raw iac_foxglove_ws
                      PRIVATE iac_warnings)
add_executable(iac-foxglove-bridge main.cc)
target_link_libraries(iac-foxglove-bridge PRIVATE iac_svc_foxglove_bridge iac_warnings)
