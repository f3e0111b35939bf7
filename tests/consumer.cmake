# api.consumer: `cmake --install` of this build into a fresh prefix, the
# installed headers checked (closed under their includes, no private
# dependency named), then tests/consumer configured, built and run
# against the installed package only.
# -DBUILD=<sbv build dir> -DSRC=<source dir> -DOUT=<scratch dir>
# -DSCENE=<gltf> -DCXX=<compiler> -DSANITIZE=<ON|OFF>
# -DPYTHON=<python3> (empty when the module was not built)
# -DPYTHON_ENV=<VAR=value;...>: also `import sbv` from the prefix.
file(REMOVE_RECURSE "${OUT}")
set(prefix "${OUT}/prefix")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD}" --prefix "${prefix}"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${err}")
endif()

# The installed headers: each quoted include resolves inside include/sbv,
# and none includes Embree, TinyGLTF, OpenImageIO, OpenEXR or TBB.
file(GLOB_RECURSE headers RELATIVE "${prefix}/include/sbv" "${prefix}/include/sbv/*.h")
list(LENGTH headers n)
if(n LESS 10)
  message(FATAL_ERROR "only ${n} headers installed under ${prefix}/include/sbv")
endif()
foreach(h IN LISTS headers)
  file(STRINGS "${prefix}/include/sbv/${h}" lines REGEX "^[ \t]*#[ \t]*include")
  foreach(l IN LISTS lines)
    if(l MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
      if(NOT EXISTS "${prefix}/include/sbv/${CMAKE_MATCH_1}")
        message(FATAL_ERROR "installed ${h} includes \"${CMAKE_MATCH_1}\", which is not installed")
      endif()
    elseif(l MATCHES "<(embree[0-9]*|tbb|oneapi|tiny_gltf|OpenImageIO|OpenEXR|Imath)[/.]")
      message(FATAL_ERROR "installed ${h} includes a private dependency: ${l}")
    endif()
  endforeach()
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
execute_process(COMMAND "${OUT}/build/sbv_consumer" "${SCENE}" "${OUT}/run"
                RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE err)
message("${log}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed (${rc})")
endif()
# It loaded the installed image module, found beside the installed library.
if(NOT log MATCHES "image_module ${prefix}/lib/sbv/libsbv_oiio.so")
  message(FATAL_ERROR "the consumer did not load the installed image module")
endif()

# The installed Python module: imported from the prefix, it renders and
# writes an EXR through the installed library and image module.
if(PYTHON)
  file(GLOB pymod "${prefix}/lib/python3/dist-packages/sbv*.so")
  if(NOT pymod)
    message(FATAL_ERROR "the Python module is built but not installed under ${prefix}/lib/python3/dist-packages")
  endif()
  set(code "import sbv, numpy as np
s = sbv.load('${SCENE}')
r = sbv.reference(s, size=(32, 32))
sbv.write_exr('${OUT}/run/py.exr', r)
assert (sbv.read_image('${OUT}/run/py.exr')['A'] == r['A']).all()
print('python_module', sbv.__file__)
print('python_image_module', sbv.image_module_path())")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${prefix}/lib/python3/dist-packages" ${PYTHON_ENV} ${PYTHON} -c "${code}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE err)
  message("${log}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "import sbv from the prefix failed (${rc})")
  endif()
  if(NOT log MATCHES "python_module ${prefix}/lib/python3/dist-packages/sbv" OR
     NOT log MATCHES "python_image_module ${prefix}/lib/sbv/libsbv_oiio.so")
    message(FATAL_ERROR "the Python module did not run from the prefix")
  endif()
endif()
