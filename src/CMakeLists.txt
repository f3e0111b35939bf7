# The layering, written once: each module and the modules its code may
# include (the rule is closed downward: a module may use what its
# dependencies use). sbv_module() below builds each module against only
# these: a module's headers are reachable as <sbv/MODULE/file.h> through an
# include root of its own (a link to src/MODULE), given to the modules
# that link it, so an include the table does not allow fails to compile.
# tests/layering checks the includes against the same table
# (layering.txt, written here) and shows a forbidden one fails.
set(sbv_layer_math "")
set(sbv_layer_util math)
set(sbv_layer_scene util math)
set(sbv_layer_shade scene util math)
set(sbv_layer_io util math)
set(sbv_layer_trace shade scene util math)
set(sbv_layer_splat shade scene util math)
set(sbv_layer_metrics trace splat shade scene util math)
set(sbv_layer_app metrics trace splat shade scene io util math)
set(sbv_layer_gl splat shade scene util math)
set(sbv_layers math util scene shade io trace splat metrics app gl)
set(sbv_layering_file ${PROJECT_BINARY_DIR}/layering.txt)
file(WRITE ${sbv_layering_file} "")
foreach(m IN LISTS sbv_layers)
  string(REPLACE ";" " " uses "${sbv_layer_${m}}")
  file(APPEND ${sbv_layering_file} "${m}: ${uses}\n")
endforeach()
set(SBV_LAYERING_FILE ${sbv_layering_file} PARENT_SCOPE)

include(GNUInstallDirs)
# The modules are static libraries compiled position-independent, so that
# libsbv.so (below) is made of the same objects as the sbv executable.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Symbols are hidden unless a public header declares them between
# SBV_API_BEGIN and SBV_API_END (util/api.h): libsbv.so exports sbv's API
# and nothing of Embree, TBB, TinyGLTF or OpenImageIO (test api.symbols).
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

# sbv_include_root(MODULE VAR): the folder holding only the link
# sbv/MODULE -> src/MODULE, so that its headers are <sbv/MODULE/file.h>.
function(sbv_include_root m var)
  set(root ${PROJECT_BINARY_DIR}/layers/${m})
  if(NOT EXISTS ${root}/sbv/${m})
    file(MAKE_DIRECTORY ${root}/sbv)
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${m} ${root}/sbv/${m} SYMBOLIC)
  endif()
  set(${var} ${root} PARENT_SCOPE)
endfunction()

# sbv_module(MODULE SOURCES...): the target sbv_MODULE, its own headers
# public through its include root, linked to the modules the table allows.
function(sbv_module m)
  sbv_include_root(${m} root)
  if(ARGN)
    add_library(sbv_${m} STATIC ${ARGN})
    target_include_directories(sbv_${m} PUBLIC ${root})
    target_link_libraries(sbv_${m} PRIVATE sbv_warnings)
    foreach(d IN LISTS sbv_layer_${m})
      target_link_libraries(sbv_${m} PUBLIC sbv_${d})
    endforeach()
  else()
    add_library(sbv_${m} INTERFACE)
    target_include_directories(sbv_${m} INTERFACE ${root})
  endif()
endfunction()

sbv_module(math)
# GLM as its users have it: sbv sets none of its configuration macros, so
# that a consumer's own (.r, .a, swizzles) still compile (api.consumer).
target_link_libraries(sbv_math INTERFACE glm::glm)

sbv_module(util
  util/error.cpp
  util/atomic_file.cpp
  util/progress.cpp
  util/heap.cpp
  util/version.cpp
  util/json_read.cpp
  util/run_limits.cpp
  util/code_dir.cpp
  util/data_dir.cpp)
target_link_libraries(sbv_util PUBLIC nlohmann_json::nlohmann_json PRIVATE ${CMAKE_DL_LIBS})
# Where the bundled scenes, thresholds and schemas are (util/data_dir.h):
# share/sbv beside an installed libsbv.so or sbv, else this source tree.
file(RELATIVE_PATH sbv_data_from_lib "/prefix/${CMAKE_INSTALL_LIBDIR}" "/prefix/${CMAKE_INSTALL_DATADIR}/sbv")
file(RELATIVE_PATH sbv_data_from_bin "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${CMAKE_INSTALL_DATADIR}/sbv")
set_source_files_properties(util/data_dir.cpp PROPERTIES COMPILE_DEFINITIONS
  "SBV_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}\";SBV_DATA_FROM_LIB=\"${sbv_data_from_lib}\";SBV_DATA_FROM_BIN=\"${sbv_data_from_bin}\"")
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

sbv_module(scene
  scene/scene.cpp
  scene/animation.cpp
  scene/camera.cpp
  scene/camera_export.cpp
  scene/gltf_load.cpp
  scene/gltf_safety.cpp
  scene/scene_info.cpp
  scene/gltf_write.cpp
  scene/point_import.cpp)
target_link_libraries(sbv_scene PRIVATE TinyGLTF::TinyGLTF)

sbv_module(shade
  shade/shade.cpp
  shade/volume.cpp)

sbv_module(io
  io/image_io.cpp
  io/heatmap.cpp)
target_link_libraries(sbv_io PRIVATE ${CMAKE_DL_LIBS})
# OpenImageIO lives in a module that sbv_io loads on the first image it
# reads or writes (io/image_backend.h): commands that touch no image start
# without OpenImageIO's few hundred libraries.
add_library(sbv_oiio MODULE io/oiio_module.cpp)
sbv_include_root(io sbv_io_root)
target_include_directories(sbv_oiio PRIVATE ${sbv_io_root})
target_link_libraries(sbv_oiio PRIVATE sbv_util OpenImageIO::OpenImageIO sbv_warnings)
# Where an installed sbv finds the module: LIBDIR/sbv, from BINDIR.
file(RELATIVE_PATH sbv_module_from_bin "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${CMAKE_INSTALL_LIBDIR}/sbv")
target_compile_definitions(sbv_io PRIVATE SBV_OIIO_MODULE_BUILD_PATH="$<TARGET_FILE:sbv_oiio>"
  SBV_MODULE_FROM_BIN="${sbv_module_from_bin}")
add_dependencies(sbv_io sbv_oiio)

sbv_module(trace
  trace/embree_scene.cpp
  trace/reference.cpp
  trace/sphere_bins.cpp
  trace/stress.cpp)
target_link_libraries(sbv_trace PRIVATE embree TBB::tbb)

sbv_module(splat
  splat/raster.cpp
  splat/methods.cpp
  splat/splat.cpp
  splat/budget.cpp)
target_link_libraries(sbv_splat PRIVATE TBB::tbb)

# The computations over images and fragment logs; nothing of files.
sbv_module(metrics
  metrics/metrics.cpp
  metrics/flip.cpp
  metrics/reproject.cpp
  metrics/pop_events.cpp)
target_link_libraries(sbv_metrics PUBLIC nlohmann_json::nlohmann_json PRIVATE TBB::tbb)

# The application layer: validate, check, gates, merge, pareto, scaling,
# and the metric groups (every file in app/groups/ is built: a new group
# is its file and its row).
file(GLOB sbv_group_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/groups/*.cpp)
sbv_module(app
  app/validation.cpp
  app/check.cpp
  app/check_slips.cpp
  app/gates.cpp
  app/baseline.cpp
  app/summary.cpp
  app/merge.cpp
  app/pareto.cpp
  app/scaling.cpp
  ${sbv_group_files})
target_link_libraries(sbv_app PRIVATE TBB::tbb)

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
    sbv_module(gl gl/gl_renderer.cpp)
    target_link_libraries(sbv_gl PRIVATE PkgConfig::EPOXY ${CMAKE_DL_LIBS})
    target_compile_definitions(sbv_gl PUBLIC SBV_HAVE_GL)
  else()
    message(STATUS "sbv: the OpenGL backend is left out: libepoxy-dev with libegl-dev and libgl-dev not found (cmake/install-deps.sh installs them)")
  endif()
endif()

# sbv as a library other projects link (docs/api.md): libsbv.so,
# every module's objects whole, with Embree, TinyGLTF and TBB as private
# dependencies; its public headers (kSbvPublicHeaders) use only GLM and
# nlohmann-json. Installed with an exported sbv::sbv target.
set(sbv_lib_modules sbv_util sbv_scene sbv_shade sbv_io sbv_trace sbv_splat sbv_metrics sbv_app)
if(TARGET sbv_gl)
  list(APPEND sbv_lib_modules sbv_gl)  # the OpenGL backend too, where it is built
endif()
add_library(sbv_lib SHARED sbv.cpp)
foreach(m IN LISTS sbv_lib_modules)
  target_sources(sbv_lib PRIVATE $<TARGET_OBJECTS:${m}>)
endforeach()
target_link_libraries(sbv_lib PUBLIC glm::glm nlohmann_json::nlohmann_json
  PRIVATE embree TBB::tbb TinyGLTF::TinyGLTF ${CMAKE_DL_LIBS} sbv_warnings)
add_dependencies(sbv_lib ${sbv_lib_modules} sbv_oiio)
if(TARGET sbv_gl)
  target_link_libraries(sbv_lib PRIVATE PkgConfig::EPOXY)
  target_compile_definitions(sbv_lib PUBLIC SBV_HAVE_GL)
endif()
# <sbv/sbv.h> and every <sbv/MODULE/...>: the build's root holds the link
# sbv -> src, the installed one include/sbv; nothing else goes on a
# consumer's include path.
set(sbv_all_root ${PROJECT_BINARY_DIR}/layers/all)
if(NOT EXISTS ${sbv_all_root}/sbv)
  file(MAKE_DIRECTORY ${sbv_all_root})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${sbv_all_root}/sbv SYMBOLIC)
endif()
target_include_directories(sbv_lib PUBLIC
  $<BUILD_INTERFACE:${sbv_all_root}>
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
  app/baseline.h app/check.h app/gates.h app/merge.h app/validation.h metrics/flip.h metrics/metrics.h
  scene/animation.h scene/camera.h scene/camera_export.h scene/gltf_load.h scene/gltf_write.h scene/point_import.h scene/scene.h scene/scene_info.h
  shade/volume.h
  splat/method.h splat/splat.h
  trace/reference.h
  util/api.h util/data_dir.h util/error.h util/image.h util/json_read.h util/plane.h util/progress.h util/run_limits.h util/version.h)
if(TARGET sbv_gl)
  list(APPEND kSbvPublicHeaders gl/gl_renderer.h)
endif()
foreach(h IN LISTS kSbvPublicHeaders)
  get_filename_component(dir "${h}" DIRECTORY)
  install(FILES ${h} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sbv/${dir})
endforeach()
install(TARGETS sbv_lib EXPORT sbvTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS sbv_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/sbv)
# The bundled scenes (each with its thresholds.json) and the schemas.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sbv/scenes
  FILES_MATCHING PATTERN "*.gltf" PATTERN "*.glb" PATTERN "*.bin" PATTERN "*.png" PATTERN "*.json" PATTERN "LICENSE*" PATTERN "README.md")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/report/schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sbv/schemas FILES_MATCHING PATTERN "*.json")
install(EXPORT sbvTargets NAMESPACE sbv:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sbv)
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/sbvConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sbvConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sbv)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sbvConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sbvConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/sbvConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sbv)

option(SBV_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-numpy)" ON)
if(SBV_BUILD_PYTHON)
  add_subdirectory(python)
  set(SBV_PYTHON_MODULE_DIR ${SBV_PYTHON_MODULE_DIR} PARENT_SCOPE)
  set(SBV_PYTHON_INSTALL_DIR ${SBV_PYTHON_INSTALL_DIR} PARENT_SCOPE)
endif()
