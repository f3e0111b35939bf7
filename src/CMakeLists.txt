# One target per module; the link graph enforces the layering
# math <- util <- scene <- shade <- trace / io. The modules are static
# libraries compiled position-independent, so that libsbv.so (below) is
# made of the same objects as the sbv executable.
include(GNUInstallDirs)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_library(sbv_math INTERFACE)
target_include_directories(sbv_math INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sbv_math INTERFACE glm::glm)
# How GLM is configured for sbv's types; libsbv.so's users get the same.
set(sbv_glm_definitions GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_compile_definitions(sbv_math INTERFACE ${sbv_glm_definitions})

add_library(sbv_util STATIC
  util/error.cpp
  util/atomic_file.cpp
  util/progress.cpp
  util/heap.cpp
  util/version.cpp
  util/json_read.cpp
  util/run_limits.cpp)
target_link_libraries(sbv_util PUBLIC sbv_math nlohmann_json::nlohmann_json PRIVATE sbv_warnings)
# The build id (util/version.h): the commit and whether tracked files
# differ from it, read when the build is configured.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  OUTPUT_VARIABLE sbv_commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE sbv_git_rc)
if(sbv_git_rc EQUAL 0 AND sbv_commit)
  set(sbv_commit "g${sbv_commit}")
  execute_process(COMMAND git diff --quiet HEAD -- WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} RESULT_VARIABLE sbv_dirty ERROR_QUIET)
  if(NOT sbv_dirty EQUAL 0)
    string(APPEND sbv_commit ".dirty")
  endif()
else()
  set(sbv_commit "unknown")
endif()
set(sbv_build_type "${CMAKE_BUILD_TYPE}")
if(NOT sbv_build_type)
  set(sbv_build_type "none")
endif()
if(SBV_SANITIZE)
  string(APPEND sbv_build_type "-sanitize")
endif()
set_source_files_properties(util/version.cpp PROPERTIES COMPILE_DEFINITIONS
  "SBV_VERSION=\"${PROJECT_VERSION}\";SBV_COMMIT=\"${sbv_commit}\";SBV_BUILD_TYPE=\"${sbv_build_type}\"")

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
# Where an installed sbv finds the module: LIBDIR/sbv, from BINDIR.
file(RELATIVE_PATH sbv_module_from_bin "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${CMAKE_INSTALL_LIBDIR}/sbv")
target_compile_definitions(sbv_io PRIVATE SBV_OIIO_MODULE_BUILD_PATH="$<TARGET_FILE:sbv_oiio>"
  SBV_MODULE_FROM_BIN="${sbv_module_from_bin}")
add_dependencies(sbv_io sbv_oiio)


add_library(sbv_trace STATIC
  trace/embree_scene.cpp
  trace/reference.cpp
  trace/sphere_bins.cpp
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

# sbv as a library other projects link (README: "The C++ API"): libsbv.so,
# every module's objects whole, with Embree, TinyGLTF and TBB as private
# dependencies; its public headers (kSbvPublicHeaders) use only GLM and
# nlohmann-json. Installed with an exported sbv::sbv target.
set(sbv_lib_modules sbv_util sbv_scene sbv_shade sbv_io sbv_trace sbv_splat sbv_metrics)
add_library(sbv_lib SHARED sbv.cpp)
foreach(m IN LISTS sbv_lib_modules)
  target_sources(sbv_lib PRIVATE $<TARGET_OBJECTS:${m}>)
endforeach()
target_link_libraries(sbv_lib PUBLIC glm::glm nlohmann_json::nlohmann_json
  PRIVATE embree TBB::tbb TinyGLTF::TinyGLTF ${CMAKE_DL_LIBS} sbv_warnings)
add_dependencies(sbv_lib ${sbv_lib_modules} sbv_oiio)
target_compile_definitions(sbv_lib PUBLIC ${sbv_glm_definitions})
target_include_directories(sbv_lib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sbv>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(sbv_lib PROPERTIES OUTPUT_NAME sbv EXPORT_NAME sbv
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
add_library(sbv::sbv ALIAS sbv_lib)

# The public headers: the scene model and loader, the reference, the
# renderer, metrics, check and validation, images and the error type, and
# what they include. tests/consumer checks that the installed set is
# closed and names no private dependency.
set(kSbvPublicHeaders
  sbv.h
  io/image_io.h
  math/math.h
  math/dd.h
  metrics/check.h metrics/flip.h metrics/gates.h metrics/metrics.h metrics/validation.h
  scene/animation.h scene/camera.h scene/gltf_load.h scene/scene.h scene/scene_info.h
  shade/volume.h
  splat/method.h splat/splat.h
  trace/reference.h
  util/error.h util/image.h util/json_read.h util/plane.h util/progress.h util/run_limits.h util/version.h)
foreach(h IN LISTS kSbvPublicHeaders)
  get_filename_component(dir "${h}" DIRECTORY)
  install(FILES ${h} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sbv/${dir})
endforeach()
install(TARGETS sbv_lib EXPORT sbvTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS sbv_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/sbv)
install(EXPORT sbvTargets NAMESPACE sbv:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sbv)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/sbvConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sbvConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sbv)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sbvConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sbvConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/sbvConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sbv)

# The OpenGL backend (src/gl/, `sbv render --backend gl`): optional, built
# where libepoxy and the EGL headers are installed, else left out with a
# message (`--backend gl` then says so).
option(SBV_BUILD_GL "Build the OpenGL backend (needs libepoxy-dev, libegl-dev, libgl-dev)" ON)
if(SBV_BUILD_GL)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
  endif()
  find_path(SBV_EGL_PLATFORM_HEADER EGL/eglplatform.h)
  if(EPOXY_FOUND AND SBV_EGL_PLATFORM_HEADER)
    add_library(sbv_gl STATIC gl/gl_renderer.cpp)
    target_link_libraries(sbv_gl PUBLIC sbv_splat PRIVATE PkgConfig::EPOXY ${CMAKE_DL_LIBS} sbv_warnings)
    target_compile_definitions(sbv_gl PUBLIC SBV_HAVE_GL)
  else()
    message(STATUS "sbv: the OpenGL backend is left out: libepoxy-dev with libegl-dev and libgl-dev not found (cmake/install-deps.sh installs them)")
  endif()
endif()

option(SBV_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-numpy)" ON)
if(SBV_BUILD_PYTHON)
  add_subdirectory(python)
  set(SBV_PYTHON_MODULE_DIR ${SBV_PYTHON_MODULE_DIR} PARENT_SCOPE)
endif()
