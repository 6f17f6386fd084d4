add_library(iac_experiments experiments.cc)
target_link_libraries(iac_experiments PUBLIC iac_analysis iac_runner PRIVATE iac_warnings)
add_executable(iac-experiment main.cc)
target_link_libraries(iac-experiment PRIVATE iac_experiments CLI11::CLI11 iac_warnings)
