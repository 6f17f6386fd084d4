add_executable(iac-run main.cc)
target_link_libraries(iac-run PRIVATE iac_runner CLI11::CLI11 iac_warnings)
