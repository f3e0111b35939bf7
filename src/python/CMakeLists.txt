# `import sbv` (docs/api.md): pybind11 over libsbv.so.
# Needs Debian's python3-dev, pybind11-dev and python3-numpy; without
# them the module is left out with a message (SBV_BUILD_PYTHON=OFF skips
# the search).
#
# The interpreter: Python3_EXECUTABLE if given, else the first python3 on
# the PATH that imports numpy, else Debian's. The tests run the same one.
if(NOT DEFINED CACHE{Python3_EXECUTABLE})
  find_program(sbv_path_python python3)
  foreach(py IN ITEMS ${sbv_path_python} /usr/bin/python3)
    execute_process(COMMAND ${py} -c "import numpy" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(Python3_EXECUTABLE ${py} CACHE FILEPATH "The Python of sbv's module and tests")
      break()
    endif()
  endforeach()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_Development.Module_FOUND OR NOT Python3_NumPy_FOUND OR NOT pybind11_FOUND)
  message(STATUS "sbv Python module not built: needs python3-dev, python3-numpy and pybind11-dev (cmake/install-deps.sh)")
  return()
endif()

pybind11_add_module(sbv_python MODULE NO_EXTRAS module.cpp scene_builder.cpp)
target_link_libraries(sbv_python PRIVATE sbv_lib sbv_warnings)
# pybind11's own headers are not ours to warn about.
target_compile_options(sbv_python PRIVATE -Wno-unused-parameter)
set_target_properties(sbv_python PROPERTIES OUTPUT_NAME sbv
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python
  INSTALL_RPATH "$ORIGIN/../..")
# Installed where the interpreter looks under the prefix: Debian's python3
# reads PREFIX/lib/python3.X/dist-packages (for /usr/local), others
# site-packages; libsbv.so is two folders up (lib/). Set
# SBV_PYTHON_INSTALL_DIR for another place.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import sys, sysconfig; v = sys.version_info; print('lib/python%d.%d/%s' % (v[0], v[1], 'dist-packages' if 'dist-packages' in sysconfig.get_path('platlib') else 'site-packages'))"
  OUTPUT_VARIABLE sbv_python_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
set(SBV_PYTHON_INSTALL_DIR "${sbv_python_dir}" CACHE STRING "Where cmake --install puts the sbv module, relative to the prefix")
install(TARGETS sbv_python LIBRARY DESTINATION ${SBV_PYTHON_INSTALL_DIR})
# The type stubs, beside the module.
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/sbv.pyi DESTINATION ${SBV_PYTHON_INSTALL_DIR})
set(SBV_PYTHON_MODULE_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
set(SBV_PYTHON_INSTALL_DIR ${SBV_PYTHON_INSTALL_DIR} PARENT_SCOPE)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/sbv.pyi ${PROJECT_BINARY_DIR}/python/sbv.pyi COPYONLY)
