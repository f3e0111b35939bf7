# A project outside sbv that uses the installed package, as a renderer's
# own test suite would (README: "The C++ API"). Built by the ctest
# api.consumer (tests/consumer.cmake) against a fresh `cmake --install`.
cmake_minimum_required(VERSION 3.25)
project(sbv_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(sbv 0.1 REQUIRED)

add_executable(sbv_consumer consumer.cpp)
target_link_libraries(sbv_consumer PRIVATE sbv::sbv)
target_compile_options(sbv_consumer PRIVATE -Wall -Wextra -Werror)
