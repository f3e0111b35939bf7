# Fails unless FILE equals what TOOL (sbv_schema_rows) makes of it from the
# metric groups' rows; SBV_UPDATE_GOLDEN=1 rewrites FILE. -DWITHOUT=--without;GROUP
# makes it from the table less that row (the control).
execute_process(COMMAND ${TOOL} ${FILE} ${WITHOUT} OUTPUT_FILE ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sbv_schema_rows failed: ${rc}")
endif()
if("$ENV{SBV_UPDATE_GOLDEN}" STREQUAL "1" AND NOT WITHOUT)
  file(COPY_FILE ${OUT} ${FILE})
  return()
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${FILE} RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  execute_process(COMMAND diff ${FILE} ${OUT})
  message(FATAL_ERROR "${FILE} is not what the metric groups' rows make of it (the lines above); rewrite it with SBV_UPDATE_GOLDEN=1")
endif()
