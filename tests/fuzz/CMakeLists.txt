# Fuzz targets (docs/fuzzing.md): one libFuzzer target per parser, each
# defining LLVMFuzzerTestOneInput.
#   IAC_FUZZ=ON (clang-14, deploy/fuzz): each is a libFuzzer executable.
#   Otherwise: each links the replay driver and ctest replays its seeds
#   (seeds/<target>/, real files), its corpus (corpus/<target>/, what the runs
#   found, minimised) and every crash found so far (crashes/<target>/).
set(IAC_FUZZ_TARGETS fuzz_mcap fuzz_config fuzz_samples fuzz_snapshot)
set(fuzz_mcap_SOURCES mcap_fuzz.cc)
set(fuzz_mcap_LIBS iac_mcap)
set(fuzz_config_SOURCES config_fuzz.cc)
set(fuzz_config_LIBS iac_config)
set(fuzz_samples_SOURCES samples_fuzz.cc)
set(fuzz_samples_LIBS iac_dds_raw iac_worlds)
set(fuzz_snapshot_SOURCES snapshot_fuzz.cc)
set(fuzz_snapshot_LIBS iac_snapshot iac_config)

foreach(t ${IAC_FUZZ_TARGETS})
  if(IAC_FUZZ)
    add_executable(${t} ${${t}_SOURCES})
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${t} ${${t}_SOURCES} replay_main.cc)
    add_test(NAME ${t}_replay
             COMMAND ${t} ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                     ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${t})
    set_tests_properties(${t}_replay PROPERTIES TIMEOUT 120 LABELS fuzz)
  endif()
  target_link_libraries(${t} PRIVATE ${${t}_LIBS} iac_warnings)
endforeach()

# The generator of the seed samples and recordings (docs/fuzzing.md), and the
# decoder's test on the seeds and the crashes.
if(NOT IAC_FUZZ)
  iac_test(raw_decode_test SOURCES raw_decode_test.cc LIBS iac_dds_raw)
  target_compile_definitions(raw_decode_test PRIVATE IAC_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_executable(fuzz_seeds make_seeds.cc)
  target_link_libraries(fuzz_seeds PRIVATE iac_dds_raw iac_mcap iac_worlds iac_warnings)
endif()
