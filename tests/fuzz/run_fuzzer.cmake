# Runs the loader fuzzer for SECONDS from the seed folders SEEDS (read
# only) into the working corpus CORPUS; fails on any finding.
file(MAKE_DIRECTORY ${CORPUS})
execute_process(COMMAND ${FUZZER} -max_total_time=${SECONDS} -timeout=20 -rss_limit_mb=2560 -max_len=65536
                        -print_final_stats=1 -artifact_prefix=${ARTIFACTS} ${CORPUS} ${SEEDS}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the loader fuzzer found a crash, leak or timeout (exit ${rc}); see the crash-*/leak-*/timeout-* file in ${ARTIFACTS}")
endif()
