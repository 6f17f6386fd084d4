add_subdirectory(iac)
add_subdirectory(worlds)
add_subdirectory(config)
add_subdirectory(runner)
