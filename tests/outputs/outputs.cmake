# Output identity through the command line: every bundled scene validated
# (with its thresholds where it has them), one rendered over frames, one
# checked, one run in two shards and merged; the digests of every
# results.json, EXR and PNG (output_digest.cpp) are compared with
# digests.txt. SBV_UPDATE_GOLDEN=1 rewrites it: only for a change of output
# bits that is meant, said in the commit. The scenes are copied and every
# command runs in that copy with relative paths, so that the paths the
# outputs record are the same in any clone and build folder.
# -DPLANT=ARG adds ARG to every validate run (the negative control).
# Sizes keep each camera's aspect ratio; the explosion's reference (a
# detail texture integrated per ray) costs the most per pixel.
set(scenes duck-smoke explosion flythrough ground-clip single-sphere)
set(size_duck-smoke 60x40)
set(size_explosion 16x16)
set(size_flythrough 48x48)
set(size_ground-clip 48x48)
set(size_single-sphere 48x48)
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/work/scenes)
foreach(s ${scenes})
  file(COPY ${SRC}/scenes/${s} DESTINATION ${OUT}/work/scenes)
endforeach()
function(sbv_run)
  execute_process(COMMAND ${SBV} --quiet --threads 2 ${ARGN} WORKING_DIRECTORY ${OUT}/work RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc MATCHES "^[012]$")
    message(FATAL_ERROR "sbv ${ARGN} failed: ${rc}")
  endif()
endfunction()
foreach(s ${scenes})
  set(args validate scenes/${s}/${s}.gltf --size ${size_${s}} --frames 0:1:0.5)
  if(EXISTS ${OUT}/work/scenes/${s}/thresholds.json)
    list(APPEND args --thresholds scenes/${s}/thresholds.json)
  endif()
  sbv_run(${args} ${PLANT} --out out/validate-${s})
endforeach()
sbv_run(reference scenes/flythrough/flythrough.gltf --size 40x40 --time 0.5 --out out/reference)
sbv_run(render scenes/explosion/explosion.gltf --size 40x40 --frames 0:1:0.5 --method soft --out out/render)
sbv_run(check scenes/ground-clip/ground-clip.gltf --candidate out/validate-ground-clip/spherical/render.exr
        --time 0 --out out/check)
foreach(k 1 2)
  sbv_run(validate scenes/flythrough/flythrough.gltf --size 32x32 --frames 0:1:0.25 --methods spherical,planar --shard ${k}/2
          --out out/shard${k})
endforeach()
sbv_run(merge out/shard1/results.json out/shard2/results.json --out out/merge)
execute_process(COMMAND ${DIGEST} ${OUT}/work/out OUTPUT_FILE ${OUT}/digests.txt RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sbv_output_digest failed: ${rc}")
endif()
set(expected ${SRC}/tests/outputs/digests.txt)
if("$ENV{SBV_UPDATE_GOLDEN}" STREQUAL "1")
  file(COPY_FILE ${OUT}/digests.txt ${expected})
  message(STATUS "rewrote ${expected}")
  return()
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/digests.txt ${expected} RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  execute_process(COMMAND diff ${expected} ${OUT}/digests.txt)
  message(FATAL_ERROR "outputs differ from tests/outputs/digests.txt (the lines above; new files only add lines)")
endif()
