add_library(iac_analysis analysis.cc)
target_link_libraries(iac_analysis PUBLIC iac_core iac_worlds PRIVATE iac_warnings)
