# deploy/: the compose file against the launcher's manifest (and a self-test
# that breaks copies of them, to show the check can fail), and the launcher's
# process handling on stand-ins for the services. Debian's python3 for PyYAML.
add_test(NAME deploy_compose_matches_launcher
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compose_matches_launcher.py)
add_test(NAME deploy_compose_check_catches_mismatch
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compose_matches_launcher.py --self-test)
add_test(NAME deploy_launcher_fake_stack
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/launcher_fake_stack.sh $<TARGET_FILE:iac-run>)
set_tests_properties(deploy_launcher_fake_stack PROPERTIES TIMEOUT 300)
# deploy/pki (docs/security.md): what it makes, what verify names, what it refuses.
add_test(NAME deploy_pki COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pki_test.sh $<TARGET_FILE:iac-tool>)
set_tests_properties(deploy_pki PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
# The production image without a Docker engine (docs/deploy.md, "The image"):
# the Dockerfile's stages, non-root user, HEALTHCHECK and ports, and the
# compose file through `docker-compose config`; the self-test shows the old
# single-stage Dockerfile and broken copies fail. Then the runtime stage's
# package list, from the built executables.
add_test(NAME deploy_container_check
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/container_check.py)
add_test(NAME deploy_container_check_catches_mistakes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/container_check.py --self-test)
add_test(NAME deploy_runtime_packages
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/runtime_packages_test.sh
                 $<TARGET_FILE:iac-world-bridge> $<TARGET_FILE:iac-predictor> $<TARGET_FILE:iac-assessor>
                 $<TARGET_FILE:iac-selector> $<TARGET_FILE:iac-recorder> $<TARGET_FILE:iac-tool>
                 $<TARGET_FILE:iac-run>)
set_tests_properties(deploy_container_check deploy_container_check_catches_mistakes
                     deploy_runtime_packages PROPERTIES TIMEOUT 60)
# deploy/bench-report (docs/performance.md): each figure's median, range,
# baseline and ratio on a hand-made bench-all folder; a missing output named.
add_test(NAME deploy_bench_report COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_report_test.py)
set_tests_properties(deploy_bench_report PROPERTIES TIMEOUT 60)
