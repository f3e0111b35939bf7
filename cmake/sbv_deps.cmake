# Finds sbv's dependencies (all from Debian's packages) as imported targets.

find_package(embree 3.13 CONFIG REQUIRED)      # target: embree
find_package(glm CONFIG REQUIRED)              # target: glm::glm
find_package(TinyGLTF CONFIG REQUIRED)         # target: TinyGLTF::TinyGLTF (shared lib on Debian)
find_package(nlohmann_json 3 CONFIG REQUIRED)  # target: nlohmann_json::nlohmann_json
find_package(CLI11 CONFIG REQUIRED)            # target: CLI11::CLI11
find_package(TBB CONFIG REQUIRED)              # target: TBB::tbb
find_package(OpenImageIO CONFIG REQUIRED)      # target: OpenImageIO::OpenImageIO

# Debian's OpenImageIO target lists /usr/include/opencv4 as an include
# directory although libopenimageio-dev does not depend on OpenCV; CMake's
# generate step then fails. Drop include directories that do not exist.
foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
  if(_dirs)
    set(_kept "")
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^\\$<" OR EXISTS "${_d}")
        list(APPEND _kept "${_d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_kept}")
  endif()
endforeach()
