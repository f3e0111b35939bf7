# Runs `sbv --threads 1 ARGS --out OUT1` and `sbv --threads 2 ARGS --out OUT2`
# and fails unless FILE is byte-identical in both (deterministic output).
foreach(n 1 2)
  execute_process(COMMAND ${SBV} --threads ${n} ${ARGS} --out ${OUT}${n} RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "sbv --threads ${n} failed: ${rc}")
  endif()
endforeach()
foreach(f ${FILES})
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}1/${f} ${OUT}2/${f} RESULT_VARIABLE diff)
  if(NOT diff EQUAL 0)
    message(FATAL_ERROR "${f} differs between 1 and 2 threads")
  endif()
endforeach()
