# A project outside sbv that uses the installed package, as a renderer's
# own test suite would (docs/api.md). Built by the ctest
# api.consumer (tests/consumer.cmake) against a fresh `cmake --install`.
cmake_minimum_required(VERSION 3.25)
project(sbv_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(sbv 0.1 REQUIRED)

add_executable(sbv_consumer consumer.cpp)
target_link_libraries(sbv_consumer PRIVATE sbv::sbv)
# A hostile tree: the consumer's own scene/scene.h and util/error.h first
# on the include path, and GLM configured its own way (left-handed,
# zero-to-one depth, colour members .r .a in use: consumer.cpp).
target_include_directories(sbv_consumer BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/hostile)
target_compile_definitions(sbv_consumer PRIVATE GLM_FORCE_LEFT_HANDED GLM_FORCE_DEPTH_ZERO_TO_ONE)
# The control (api.consumer_control): GLM as sbv once forced it on its
# users; consumer.cpp's .r must then fail to compile.
option(SBV_CONSUMER_CONTROL "Build with GLM_FORCE_XYZW_ONLY (must fail)" OFF)
if(SBV_CONSUMER_CONTROL)
  target_compile_definitions(sbv_consumer PRIVATE GLM_FORCE_XYZW_ONLY)
endif()
target_compile_options(sbv_consumer PRIVATE -Wall -Wextra -Werror)
