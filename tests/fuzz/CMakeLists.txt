# libFuzzer target for the glTF loader: any bytes, as a .gltf or a .glb,
# must end in a scene or a located sbv::Error; a scene that loads is also
# summarised and rendered at 4x4 by both sides.
add_executable(sbv_fuzz_loader fuzz_loader.cpp)
target_link_libraries(sbv_fuzz_loader PRIVATE sbv_trace sbv_splat sbv_warnings)
target_link_options(sbv_fuzz_loader PRIVATE -fsanitize=fuzzer)

# Bounded run in CI: SBV_FUZZ_SECONDS (default 60) from a seed corpus of
# every bundled and real scene and every hostile case. A finding fails the
# test and leaves crash-* files in the build folder (README: Fuzzing).
set(SBV_FUZZ_SECONDS 60 CACHE STRING "Seconds the fuzz.loader ctest runs")
add_test(NAME fuzz.loader
  COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:sbv_fuzz_loader> -DSECONDS=${SBV_FUZZ_SECONDS}
          -DCORPUS=${CMAKE_CURRENT_BINARY_DIR}/corpus -DARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/
          "-DSEEDS=${PROJECT_SOURCE_DIR}/scenes;${PROJECT_SOURCE_DIR}/tests/data/hostile;${PROJECT_SOURCE_DIR}/tests/fuzz/corpus"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
set_tests_properties(fuzz.loader PROPERTIES LABELS fuzz TIMEOUT 900)
