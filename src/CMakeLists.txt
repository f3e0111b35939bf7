# One target per module; the link graph enforces the layering
# math <- util <- scene <- shade <- trace / io.

add_library(sbv_math INTERFACE)
target_include_directories(sbv_math INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sbv_math INTERFACE glm::glm)
target_compile_definitions(sbv_math INTERFACE GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)

add_library(sbv_util STATIC
  util/error.cpp
  util/atomic_file.cpp
  util/progress.cpp)
target_link_libraries(sbv_util PUBLIC sbv_math PRIVATE nlohmann_json::nlohmann_json sbv_warnings)
target_compile_definitions(sbv_util PUBLIC SBV_VERSION="${PROJECT_VERSION}")

add_library(sbv_scene STATIC
  scene/scene.cpp
  scene/animation.cpp
  scene/camera.cpp
  scene/camera_export.cpp
  scene/gltf_load.cpp
  scene/gltf_safety.cpp
  scene/scene_info.cpp)
target_link_libraries(sbv_scene PUBLIC sbv_util nlohmann_json::nlohmann_json
  PRIVATE TinyGLTF::TinyGLTF sbv_warnings)

add_library(sbv_shade STATIC
  shade/shade.cpp
  shade/volume.cpp)
target_link_libraries(sbv_shade PUBLIC sbv_scene PRIVATE sbv_warnings)

# OpenImageIO lives in a module that sbv_io loads on the first image it
# reads or writes (io/image_backend.h): commands that touch no image start
# without OpenImageIO's few hundred libraries.
add_library(sbv_oiio MODULE io/oiio_module.cpp)
target_link_libraries(sbv_oiio PRIVATE sbv_util OpenImageIO::OpenImageIO sbv_warnings)
set_target_properties(sbv_util PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(sbv_io STATIC
  io/image_io.cpp
  io/heatmap.cpp)
target_link_libraries(sbv_io PUBLIC sbv_util PRIVATE ${CMAKE_DL_LIBS} sbv_warnings)
target_compile_definitions(sbv_io PRIVATE SBV_OIIO_MODULE_BUILD_PATH="$<TARGET_FILE:sbv_oiio>")
add_dependencies(sbv_io sbv_oiio)


add_library(sbv_trace STATIC
  trace/embree_scene.cpp
  trace/reference.cpp
  trace/stress.cpp)
target_link_libraries(sbv_trace PUBLIC sbv_shade PRIVATE embree TBB::tbb sbv_warnings)

add_library(sbv_splat STATIC
  splat/raster.cpp
  splat/methods.cpp
  splat/splat.cpp)
target_link_libraries(sbv_splat PUBLIC sbv_shade PRIVATE TBB::tbb sbv_warnings)

add_library(sbv_metrics STATIC
  metrics/metrics.cpp)
target_link_libraries(sbv_metrics PUBLIC sbv_splat nlohmann_json::nlohmann_json PRIVATE sbv_warnings)
target_sources(sbv_metrics PRIVATE metrics/budget.cpp metrics/check.cpp metrics/flip.cpp metrics/gates.cpp metrics/merge.cpp metrics/pareto.cpp metrics/scaling.cpp metrics/validation.cpp)
target_link_libraries(sbv_metrics PUBLIC sbv_trace sbv_util PRIVATE sbv_io TBB::tbb)
