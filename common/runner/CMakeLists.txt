add_library(iac_runner runner.cc pool.cc)
target_link_libraries(iac_runner PUBLIC iac_config iac_core iac_worlds Threads::Threads
                      nlohmann_json::nlohmann_json PRIVATE iac_warnings)
