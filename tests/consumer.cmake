# api.consumer: `cmake --install` of this build into a fresh prefix, the
# installed headers checked (closed under their includes, no private
# dependency named), then tests/consumer configured, built and run
# against the installed package only.
# -DBUILD=<sbv build dir> -DSRC=<source dir> -DOUT=<scratch dir>
# -DCXX=<compiler> -DSANITIZE=<ON|OFF> -DCONTROL=ON: build with GLM as sbv
# once forced it (must fail to compile)
# -DPYTHON=<python3> (empty when the module was not built)
# -DPYTHON_DIR=<where the module installs, relative to the prefix>
# -DPYTHON_ENV=<VAR=value;...>: also `import sbv` from the prefix.
file(REMOVE_RECURSE "${OUT}")
set(prefix "${OUT}/prefix")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD}" --prefix "${prefix}"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${err}")
endif()

# The installed headers: each includes sbv's own as <sbv/...>, resolved
# inside include/sbv (a quoted include would search the consumer's include
# path), none includes Embree, TinyGLTF, OpenImageIO, OpenEXR or TBB, and
# none configures GLM for its users.
file(GLOB_RECURSE headers RELATIVE "${prefix}/include/sbv" "${prefix}/include/sbv/*.h")
list(LENGTH headers n)
if(n LESS 10)
  message(FATAL_ERROR "only ${n} headers installed under ${prefix}/include/sbv")
endif()
foreach(h IN LISTS headers)
  file(STRINGS "${prefix}/include/sbv/${h}" lines REGEX "^[ \t]*#[ \t]*include")
  foreach(l IN LISTS lines)
    if(l MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
      message(FATAL_ERROR "installed ${h} includes \"${CMAKE_MATCH_1}\" with quotes; sbv's headers include <sbv/...>")
    elseif(l MATCHES "#[ \t]*include[ \t]*<sbv/([^>]+)>")
      if(NOT EXISTS "${prefix}/include/sbv/${CMAKE_MATCH_1}")
        message(FATAL_ERROR "installed ${h} includes <sbv/${CMAKE_MATCH_1}>, which is not installed")
      endif()
    elseif(l MATCHES "<(embree[0-9]*|tbb|oneapi|tiny_gltf|OpenImageIO|OpenEXR|Imath)[/.]")
      message(FATAL_ERROR "installed ${h} includes a private dependency: ${l}")
    elseif(l MATCHES "<glm/gtx/")
      message(FATAL_ERROR "installed ${h} includes an experimental GLM header (it would need GLM_ENABLE_EXPERIMENTAL): ${l}")
    endif()
  endforeach()
  file(STRINGS "${prefix}/include/sbv/${h}" glm_config REGEX "#[ \t]*define[ \t]+GLM_")
  if(glm_config)
    message(FATAL_ERROR "installed ${h} configures GLM: ${glm_config}")
  endif()
endforeach()
file(GLOB targets_files "${prefix}/lib/cmake/sbv/*.cmake")
foreach(f IN LISTS targets_files)
  file(STRINGS "${f}" glm_config REGEX "GLM_")
  if(glm_config)
    message(FATAL_ERROR "${f} sets GLM's configuration on its users: ${glm_config}")
  endif()
endforeach()
# The bundled data: scenes with their thresholds, and the schemas.
foreach(f share/sbv/scenes/duck-smoke/duck-smoke.gltf share/sbv/scenes/duck-smoke/thresholds.json share/sbv/schemas/results.schema.json)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
foreach(f lib/cmake/sbv/sbvConfig.cmake lib/cmake/sbv/sbvConfigVersion.cmake bin/sbv lib/sbv/libsbv_oiio.so)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()

set(flags "")
if(SANITIZE)
  set(flags "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined")
endif()
if(CONTROL)
  list(APPEND flags -DSBV_CONSUMER_CONTROL=ON)
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S "${SRC}/tests/consumer" -B "${OUT}/build" -DCMAKE_BUILD_TYPE=Release
                        "-DCMAKE_CXX_COMPILER=${CXX}" "-DCMAKE_PREFIX_PATH=${prefix}" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF ${flags}
                RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer against ${prefix} failed:\n${log}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build "${OUT}/build" RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed:\n${log}")
endif()
file(MAKE_DIRECTORY "${OUT}/run")
# The bundled scene by name, found in the prefix's share/sbv (the source
# tree hidden from it by SBV_DATA_DIR pointing at the prefix too).
execute_process(COMMAND ${CMAKE_COMMAND} -E env "SBV_DATA_DIR=${prefix}/share/sbv" "${OUT}/build/sbv_consumer" ground-clip "${OUT}/run"
                RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE err)
message("${log}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed (${rc})")
endif()
# It loaded the installed image module, found beside the installed library.
if(NOT log MATCHES "image_module ${prefix}/lib/sbv/libsbv_oiio.so")
  message(FATAL_ERROR "the consumer did not load the installed image module")
endif()
if(NOT log MATCHES "scene ${prefix}/share/sbv/scenes/ground-clip/ground-clip.gltf")
  message(FATAL_ERROR "the consumer did not find the bundled scene in the prefix")
endif()
# Without SBV_DATA_DIR the library finds share/sbv beside itself.
execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=SBV_DATA_DIR "${OUT}/build/sbv_consumer" ground-clip "${OUT}/run"
                RESULT_VARIABLE rc OUTPUT_VARIABLE log2 ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT log2 MATCHES "data_dir ${prefix}/share/sbv")
  message(FATAL_ERROR "the installed library did not find share/sbv beside itself (${rc}):\n${log2}${err}")
endif()

# The installed Python module: imported from the prefix, it renders and
# writes an EXR through the installed library and image module.
if(PYTHON)
  set(pydir "${prefix}/${PYTHON_DIR}")
  file(GLOB pymod "${pydir}/sbv*.so")
  if(NOT pymod OR NOT EXISTS "${pydir}/sbv.pyi")
    message(FATAL_ERROR "the Python module and its stubs are built but not installed under ${pydir}")
  endif()
  # Where Debian's python3 looks for modules installed under /usr/local.
  execute_process(COMMAND ${PYTHON} -c "import sys; print('/usr/local/${PYTHON_DIR}' in sys.path or not sys.prefix.startswith('/usr'))"
                  OUTPUT_VARIABLE on_path OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT on_path STREQUAL "True")
    message(FATAL_ERROR "${PYTHON} does not look in /usr/local/${PYTHON_DIR}: an install there would not import")
  endif()
  set(code "import sbv, numpy as np
s = sbv.load(sbv.bundled_scene('ground-clip'))
assert sbv.data_dir() == '${prefix}/share/sbv', sbv.data_dir()
r = sbv.reference(s, size=(32, 32))
sbv.write_exr('${OUT}/run/py.exr', r)
assert (sbv.read_image('${OUT}/run/py.exr')['A'] == r['A']).all()
print('python_module', sbv.__file__)
print('python_image_module', sbv.image_module_path())")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${pydir}" ${PYTHON_ENV} ${PYTHON} -c "${code}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE err)
  message("${log}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "import sbv from the prefix failed (${rc})")
  endif()
  if(NOT log MATCHES "python_module ${pydir}/sbv" OR
     NOT log MATCHES "python_image_module ${prefix}/lib/sbv/libsbv_oiio.so")
    message(FATAL_ERROR "the Python module did not run from the prefix")
  endif()
endif()
