# Generator of the bundled scenes (see scenes/README.md).
add_executable(sbv_make_scenes make_scenes.cpp)
target_link_libraries(sbv_make_scenes PRIVATE sbv_util sbv_gltf_builder sbv_warnings)

# The generator's helpers around the library's glTF writer, shared with the tests.
add_library(sbv_gltf_builder INTERFACE)
target_include_directories(sbv_gltf_builder INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sbv_gltf_builder INTERFACE sbv_scene sbv_util nlohmann_json::nlohmann_json)
