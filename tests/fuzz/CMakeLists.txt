# libFuzzer target for the glTF loader: any bytes, as a .gltf or a .glb,
# must end in a scene or a located sbv::Error; a scene that loads is also
# summarised and rendered at 4x4 by both sides.
add_executable(sbv_fuzz_loader fuzz_loader.cpp)
target_link_libraries(sbv_fuzz_loader PRIVATE sbv_trace sbv_splat sbv_warnings)
target_link_options(sbv_fuzz_loader PRIVATE -fsanitize=fuzzer)

# Bounded run in CI: SBV_FUZZ_SECONDS (default 60) from a seed corpus of
# every bundled and real scene and every hostile case. A finding fails the
# test and leaves crash-* files in the build folder (docs/bad-input.md, "Fuzzing").
set(SBV_FUZZ_SECONDS 60 CACHE STRING "Seconds the fuzz.loader ctest runs")
add_test(NAME fuzz.loader
  COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:sbv_fuzz_loader> -DSECONDS=${SBV_FUZZ_SECONDS}
          -DCORPUS=${CMAKE_CURRENT_BINARY_DIR}/corpus -DARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/
          "-DSEEDS=${PROJECT_SOURCE_DIR}/scenes;${PROJECT_SOURCE_DIR}/tests/data/hostile;${PROJECT_SOURCE_DIR}/tests/fuzz/corpus"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
set_tests_properties(fuzz.loader PROPERTIES LABELS fuzz TIMEOUT 900)

# The same for sbv's other JSON inputs: thresholds files and shards'
# results.json (tests/fuzz/fuzz_json.cpp), seeded with the bundled
# thresholds and a shard of the flythrough.
add_executable(sbv_fuzz_json fuzz_json.cpp)
target_link_libraries(sbv_fuzz_json PRIVATE sbv_app sbv_warnings)
target_link_options(sbv_fuzz_json PRIVATE -fsanitize=fuzzer)
set(SBV_FUZZ_JSON_SECONDS 30 CACHE STRING "Seconds the fuzz.json ctest runs")
file(GLOB _thresholds ${PROJECT_SOURCE_DIR}/scenes/*/thresholds.json)
add_test(NAME fuzz.json
  COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:sbv_fuzz_json> -DSECONDS=${SBV_FUZZ_JSON_SECONDS}
          -DCORPUS=${CMAKE_CURRENT_BINARY_DIR}/json-corpus -DARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/json-
          "-DSEEDS=${PROJECT_SOURCE_DIR}/tests/fuzz/json-corpus"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
set_tests_properties(fuzz.json PROPERTIES LABELS fuzz TIMEOUT 600)
