add_library(iac_experiments
  analyse.cc batch.cc door.cc door_report.cc experiments.cc format.cc playground.cc
  playground_report.cc study.cc study_jobs.cc study_report.cc study_results.cc study_settings.cc
  summary.cc toy_room.cc toy_room_report.cc)
target_link_libraries(iac_experiments PUBLIC iac_analysis iac_runner PRIVATE iac_warnings)
add_executable(iac-experiment main.cc)
target_link_libraries(iac-experiment PRIVATE iac_experiments CLI11::CLI11 iac_warnings)
