# Gating a renderer in your own CTest suite: sbv's exit code is the
# verdict (0 pass, 2 a gate failed, 1 only a warning bound was exceeded,
# which SKIP_RETURN_CODE shows as skipped rather than failed).
#   cmake -S docs/ci/ctest -B gates -DSBV=build/validate/sbv -DSCENE=scene.gltf -DCANDIDATE=frame.exr
#   ctest --test-dir gates --output-on-failure
cmake_minimum_required(VERSION 3.16)
project(renderer_accuracy NONE)
enable_testing()
set(SBV sbv CACHE FILEPATH "The sbv executable")
set(SCENE "" CACHE FILEPATH "The scene your renderer drew")
set(CANDIDATE "" CACHE FILEPATH "Your renderer's EXR of it")
add_test(NAME accuracy.alpha
         COMMAND ${SBV} check ${SCENE} --candidate ${CANDIDATE} --gate "candidate:pixel.alpha.rmse<=0.02"
                 --junit ${CMAKE_BINARY_DIR}/junit.xml --out ${CMAKE_BINARY_DIR}/check)
set_tests_properties(accuracy.alpha PROPERTIES SKIP_RETURN_CODE 1)
