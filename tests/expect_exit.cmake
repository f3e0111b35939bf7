# Runs CMD (a ;-list) and fails unless it exits with EXPECT and, if given,
# its stderr contains STDERR_HAS.
execute_process(COMMAND ${CMD} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT "${rc}" STREQUAL "${EXPECT}")
  message(FATAL_ERROR "expected exit ${EXPECT}, got ${rc}\nstdout: ${out}\nstderr: ${err}")
endif()
if(DEFINED STDERR_HAS AND NOT err MATCHES "${STDERR_HAS}")
  message(FATAL_ERROR "stderr lacks '${STDERR_HAS}':\n${err}")
endif()
message("exit ${rc} as expected\n${err}")
