cmake_minimum_required(VERSION 3.25)
project(sbv VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# SBV_SANITIZE: build everything with AddressSanitizer and
# UndefinedBehaviorSanitizer. About 3x slower; the test command runs the
# suite in such a build too, and any report fails it.
option(SBV_SANITIZE "Build with ASan+UBSan (slower, catches memory and UB bugs)" OFF)
# SBV_BUILD_TESTS: GoogleTest suite under ctest.
option(SBV_BUILD_TESTS "Build the GoogleTest suite" ON)
# SBV_BUILD_BENCH: Google Benchmark programs (not run by ctest).
option(SBV_BUILD_BENCH "Build the benchmarks" ON)

# SBV_FUZZ: a libFuzzer target for the glTF loader (tests/fuzz_loader.cpp),
# everything built with -fsanitize=fuzzer-no-link,address,undefined. Needs
# clang (Debian: clang, libclang-rt-14-dev). Only the fuzzer and its ctest
# `fuzz.loader` are built; the test command does so in build-fuzz/.
option(SBV_FUZZ "Build the libFuzzer loader target (clang only)" OFF)

include(cmake/sbv_deps.cmake)

# Warnings for our own targets, in one place.
add_library(sbv_warnings INTERFACE)
target_compile_options(sbv_warnings INTERFACE -Wall -Wextra)
# Floating point the same on every build: no fused multiply-adds the
# compiler chooses (a vector and a scalar lane round alike); no errno for
# sqrt and no trapping compares, so branch-free loops of them vectorise.
# None of these changes a result. -fopenmp-simd honours `#pragma omp simd`
# on loops whose lanes are independent (no OpenMP runtime, no threads).
target_compile_options(sbv_warnings INTERFACE -ffp-contract=off -fno-math-errno -fno-trapping-math -fopenmp-simd)
if(SBV_SANITIZE)
  target_compile_options(sbv_warnings INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(sbv_warnings INTERFACE -fsanitize=address,undefined)
  target_sources(sbv_warnings INTERFACE ${PROJECT_SOURCE_DIR}/cmake/asan_default_options.cpp)
endif()

if(SBV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SBV_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  target_compile_options(sbv_warnings INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(sbv_warnings INTERFACE -fsanitize=address,undefined)
  add_subdirectory(src)
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(src)
add_subdirectory(validate)
add_subdirectory(scenes)
add_subdirectory(report)

if(SBV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
