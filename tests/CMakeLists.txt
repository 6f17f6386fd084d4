iac_test(spec_test SOURCES unit/spec_test.cc LIBS iac_core)
iac_test(split_test SOURCES unit/split_test.cc LIBS iac_core)
iac_test(expert_test SOURCES unit/expert_test.cc LIBS iac_core)
iac_test(progress_test SOURCES unit/progress_test.cc LIBS iac_core)
iac_test(learner_test SOURCES unit/learner_test.cc LIBS iac_core)
iac_test(policy_test SOURCES unit/policy_test.cc LIBS iac_core)
iac_test(qlearning_test SOURCES unit/qlearning_test.cc LIBS iac_core)
iac_test(toy_room_test SOURCES unit/toy_room_test.cc LIBS iac_worlds)
iac_test(playground_test SOURCES unit/playground_test.cc LIBS iac_worlds)
iac_test(door_room_test SOURCES unit/door_room_test.cc LIBS iac_analysis iac_config)
iac_test(config_test SOURCES unit/config_test.cc LIBS iac_config)
iac_test(runner_test SOURCES unit/runner_test.cc LIBS iac_runner)

if(IAC_BENCHMARKS)
  add_subdirectory(bench)
endif()
add_subdirectory(deploy)
add_subdirectory(mcap)
add_subdirectory(recorder)
add_subdirectory(fuzz)
add_subdirectory(dashboard)
add_subdirectory(foxglove)

# Integration tests of the DDS stack: the real service executables as child
# processes, each test on a domain id of its own over the loopback XML.
foreach(t lockstep_test dds_layer_test resume_test hang_test shard_stack_test hostile_test)
  iac_test(${t} SOURCES integration/${t}.cc integration/stack.cc LIBS iac_service iac_runner)
  add_dependencies(${t} iac-world-bridge iac-predictor iac-assessor iac-selector iac-recorder)
  target_compile_definitions(${t} PRIVATE
    IAC_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml"
    IAC_WORLD_BRIDGE_EXE="$<TARGET_FILE:iac-world-bridge>"
    IAC_PREDICTOR_EXE="$<TARGET_FILE:iac-predictor>"
    IAC_ASSESSOR_EXE="$<TARGET_FILE:iac-assessor>"
    IAC_SELECTOR_EXE="$<TARGET_FILE:iac-selector>"
    IAC_RECORDER_EXE="$<TARGET_FILE:iac-recorder>")
endforeach()
# dds_layer_test also tests iac-tool status (its board, and the executable).
target_link_libraries(dds_layer_test PRIVATE iac_tools)
add_dependencies(dds_layer_test iac-tool)
target_compile_definitions(dds_layer_test PRIVATE IAC_TOOL_EXE="$<TARGET_FILE:iac-tool>")

# A robot in another network namespace runs a whole experiment with the stack.
add_test(NAME remote_robot_netns
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/remote_robot_test.sh
                 $<TARGET_FILE_DIR:iac-predictor> $<TARGET_FILE:iac-run>
                 ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-remote.xml.in)
set_tests_properties(remote_robot_netns PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)
# The same with DDS Security: the robot's certificate made from its own request (docs/security.md).
add_test(NAME remote_robot_netns_secure
         COMMAND ${CMAKE_COMMAND} -E env SECURE=1
                 ${PROJECT_SOURCE_DIR}/tests/integration/remote_robot_test.sh
                 $<TARGET_FILE_DIR:iac-predictor> $<TARGET_FILE:iac-run>
                 ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-remote.xml.in)
set_tests_properties(remote_robot_netns_secure PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)
# The robot SDK (docs/robots.md): installed, examples/robot built out of tree
# against it (CMake and pkg-config), then run by iac-stack --robot external
# and --robot PATH; iac-healthcheck on the waiting services.
add_test(NAME robot_sdk
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/robot_sdk_test.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_CXX_COMPILER} "${IAC_SANITIZE}")
set_tests_properties(robot_sdk PROPERTIES TIMEOUT 180)
# The same with the stack's side started by iac-stack run --robot external
# --dds-config (docs/robots.md), the robot with the flags the launcher printed.
add_test(NAME remote_robot_netns_launcher
         COMMAND ${CMAKE_COMMAND} -E env LAUNCHER=1
                 ${PROJECT_SOURCE_DIR}/tests/integration/remote_robot_test.sh
                 $<TARGET_FILE_DIR:iac-predictor> $<TARGET_FILE:iac-run>
                 ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-remote.xml.in)
set_tests_properties(remote_robot_netns_launcher PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)
add_test(NAME remote_robot_netns_launcher_secure
         COMMAND ${CMAKE_COMMAND} -E env LAUNCHER=1 SECURE=1
                 ${PROJECT_SOURCE_DIR}/tests/integration/remote_robot_test.sh
                 $<TARGET_FILE_DIR:iac-predictor> $<TARGET_FILE:iac-run>
                 ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-remote.xml.in)
set_tests_properties(remote_robot_netns_launcher_secure PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)
# Three predictor hosts and the rest of the stack on a fourth, then a cut link.
add_test(NAME shard_hosts_netns
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/shard_hosts_test.sh
                 $<TARGET_FILE_DIR:iac-predictor> $<TARGET_FILE:iac-tool> $<TARGET_FILE:iac-run>
                 ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-remote.xml.in)
set_tests_properties(shard_hosts_netns PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
# iac-stack run with predictor replicas, one SIGKILLed mid-run.
add_test(NAME stack_replica_kill
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/stack_replica_kill_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(stack_replica_kill PROPERTIES TIMEOUT 180)
# iac-stack restart: each service SIGKILLed mid-run and restarted rebuilds
# its state from the recording (the selector resumes; shard: one of 3 predictor
# instances with R = 1), and a chaos run of
# five kills; each equals iac-run (docs/distribution.md).
foreach(svc world_bridge predictor shard assessor selector chaos)
  add_test(NAME stack_restart_${svc}
           COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/stack_restart_test.sh ${PROJECT_BINARY_DIR} ${svc})
  set_tests_properties(stack_restart_${svc} PROPERTIES TIMEOUT 240)
endforeach()
# iac-stack add / remove: a predictor instance joins a lockstep run, another
# leaves it cleanly; the run equals iac-run (docs/distribution.md). _replicas:
# with R = 2; _restart: the joiner SIGKILLed and restarted from the recording.
add_test(NAME stack_join
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/stack_join_test.sh ${PROJECT_BINARY_DIR} 1)
add_test(NAME stack_join_replicas
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/stack_join_test.sh ${PROJECT_BINARY_DIR} 2)
add_test(NAME stack_join_restart
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/stack_join_test.sh ${PROJECT_BINARY_DIR} 1 restart)
set_tests_properties(stack_join stack_join_replicas stack_join_restart PROPERTIES TIMEOUT 240)
# iac-stack run --secure (DDS Security, docs/security.md) equals iac-run while a
# participant without a certificate, and one without MotorCommand permission,
# try to reach the stack.
add_executable(security_probe integration/security_probe.cc)
target_link_libraries(security_probe PRIVATE iac_service iac_dds_raw iac_warnings)
add_test(NAME stack_secure
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/stack_secure_test.sh ${PROJECT_BINARY_DIR}
                 $<TARGET_FILE:security_probe>)
set_tests_properties(stack_secure PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77)
# iac-stack run whose recording is ended by a full 16 MiB tmpfs (root;
# SKIP 77 when it cannot be mounted) or a SIGKILLed recorder: the error, the
# summary, the logs, doctor, and the export against iac-run (docs/deploy.md).
add_test(NAME recording_full_disk
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/recording_damage_test.sh ${PROJECT_BINARY_DIR} full-disk)
set_tests_properties(recording_full_disk PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME recording_kill
         COMMAND ${PROJECT_SOURCE_DIR}/tests/integration/recording_damage_test.sh ${PROJECT_BINARY_DIR} kill)
set_tests_properties(recording_kill PROPERTIES TIMEOUT 300)

# The experiments' measures and the study's selection rules.
iac_test(selection_test SOURCES unit/selection_test.cc LIBS iac_core)
iac_test(watch_test SOURCES unit/watch_test.cc LIBS iac_dds)
iac_test(shard_test SOURCES unit/shard_test.cc LIBS iac_core iac_config iac_runner)
# Predictor snapshots against the uninterrupted learner; damaged files; a full disk.
iac_test(snapshot_test SOURCES unit/snapshot_test.cc LIBS iac_snapshot iac_config iac_runner)
iac_test(step_protocol_test SOURCES unit/step_protocol_test.cc LIBS iac_core iac_config iac_worlds)
iac_test(analysis_test SOURCES experiments/analysis_test.cc LIBS iac_analysis iac_runner)
iac_test(experiments_test SOURCES experiments/experiments_test.cc LIBS iac_experiments)
add_test(NAME experiment_smoke
         COMMAND ${PROJECT_SOURCE_DIR}/tests/experiments/experiment_smoke.sh
                 $<TARGET_FILE:iac-experiment> ${PROJECT_SOURCE_DIR}/services/experiments/figures.py
                 $<TARGET_FILE:iac-run>)
set_tests_properties(experiment_smoke PROPERTIES TIMEOUT 120)
# The study as a job list run through GNU parallel and as an array job of a
# one-node Slurm started by the test on 127.0.0.1; the collected tables equal
# the built-in runner's (docs/experiments.md). SKIP (77) without parallel, or
# Slurm and munge, or when the daemons do not start here.
foreach(mode parallel slurm)
  add_test(NAME study_jobs_${mode}
           COMMAND ${PROJECT_SOURCE_DIR}/tests/experiments/study_jobs_test.sh
                   $<TARGET_FILE:iac-experiment> ${PROJECT_SOURCE_DIR} ${mode})
  set_tests_properties(study_jobs_${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 150)
endforeach()
# figures.py: Fig. 5's split tree drawn as a tree, --out honoured for a recording. SKIP (77)
# without matplotlib.
add_test(NAME figures_test
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/experiments/figures_test.py
                 ${PROJECT_SOURCE_DIR}/services/experiments/figures.py)
set_tests_properties(figures_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

# The command-line contract of every program and script (docs/cli.md).
add_test(NAME cli_contract COMMAND ${PROJECT_SOURCE_DIR}/tests/cli/cli_contract.sh ${PROJECT_BINARY_DIR})
set_tests_properties(cli_contract PROPERTIES TIMEOUT 300)
# iac-tool list and hz on a live stack, filter and merge of its recording,
# read back by doctor, export and @mcap/core (docs/tools.md). SKIP (77) only
# when node or npm is missing.
add_test(NAME tool_live_edit
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/tool_live_edit_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_BINARY_DIR}/npm ${CMAKE_CURRENT_BINARY_DIR}/tool_live_edit)
set_tests_properties(tool_live_edit PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)
iac_test(tools_test SOURCES unit/tools_test.cc LIBS iac_tools)
# The recordings' omgidl schema: the DHEADER members for Foxglove (docs/mcap.md).
iac_test(recording_idl_test SOURCES unit/recording_idl_test.cc LIBS iac_dds_raw)
# iac-tool doctor on hand-made healthy, cut, corrupt and empty recordings.
iac_test(doctor_test SOURCES unit/doctor_test.cc LIBS iac_tools)
# iac-tool filter and merge on hand-made recordings; hz's rate statistics and list's listing.
iac_test(edit_test SOURCES unit/edit_test.cc LIBS iac_tools)
