find_package(benchmark REQUIRED)
add_executable(iac_bench core_bench.cc)
target_link_libraries(iac_bench PRIVATE iac_runner iac_snapshot benchmark::benchmark iac_warnings)
