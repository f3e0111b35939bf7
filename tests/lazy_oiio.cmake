# Commands that touch no image never load OpenImageIO (it lives in the
# module libsbv_oiio.so, loaded on the first image): `sbv --help` and
# `sbv info` run with the dynamic loader's library trace and must not open
# libOpenImageIO; `sbv render`, which writes EXRs, must (the control that
# shows the trace sees it).
# -DSBV=<sbv> -DSCENE=<gltf> -DOUT=<dir>
function(trace out_var)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env LD_DEBUG=libs ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN} exited ${rc}:\n${err}")
  endif()
  set(${out_var} "${err}" PARENT_SCOPE)
endfunction()

trace(help ${SBV} --help)
trace(info ${SBV} info ${SCENE})
foreach(run help info)
  if(${run} MATCHES "libOpenImageIO")
    message(FATAL_ERROR "sbv ${run} loaded OpenImageIO")
  endif()
endforeach()
file(REMOVE_RECURSE ${OUT})
trace(render ${SBV} render ${SCENE} --size 16x16 --out ${OUT})
if(NOT render MATCHES "libOpenImageIO")
  message(FATAL_ERROR "sbv render wrote images without loading OpenImageIO: the trace does not show loads")
endif()
message(STATUS "--help and info: no OpenImageIO; render: loaded it")
