# Regenerates the bundled scenes into OUT and compares them with SRC/scenes.
execute_process(COMMAND ${GEN} ${OUT} ${SRC}/scenes/real/Duck/glTF/Duck.gltf RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sbv_make_scenes failed: ${rc}")
endif()
foreach(s single-sphere ground-clip flythrough duck-smoke explosion)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/${s}/${s}.gltf ${SRC}/scenes/${s}/${s}.gltf
                  RESULT_VARIABLE diff)
  if(NOT diff EQUAL 0)
    message(FATAL_ERROR "scenes/${s}/${s}.gltf differs from what sbv_make_scenes writes; regenerate it")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/explosion/explosion-detail.png ${SRC}/scenes/explosion/explosion-detail.png
                RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  message(FATAL_ERROR "scenes/explosion/explosion-detail.png differs from what sbv_make_scenes writes; regenerate it")
endif()
