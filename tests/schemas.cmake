# Every results.json sbv writes, in each mode, pareto.json, scaling.json,
# and every bundled thresholds file conform to the JSON Schemas in
# report/schemas/.
# -DSBV=... -DPY=python3 -DSRC=source dir -DOUT=scratch dir
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
set(scene ${SRC}/scenes/flythrough/flythrough.gltf)
file(WRITE ${OUT}/th.json "{\"run\": {\"size\": [32, 32]}, \"thresholds\": [
  {\"metric\": \"pixel.alpha\", \"kind\": \"fraction\", \"above\": 0.01, \"bound\": 50, \"reason\": \"fraction\"},
  {\"metric\": \"pixel.alpha.rmse\", \"method\": \"spherical\", \"bound\": 1, \"warn\": 1e-9, \"reason\": \"warns\"},
  {\"metric\": \"clipping.score\", \"method\": \"planar\", \"bound\": 1, \"reason\": \"not computed\", \"optional\": true}]}")
# One run per line, arguments separated by '|' (CMake lists cannot nest).
set(runs
  "validate|${scene}|--size|32x32|--frames|1.5:1.52:0.02|--out|${OUT}/v1"
  "validate|${scene}|--size|32x32|--metrics|pixel,popping|--methods|planar,spherical|--thresholds|${OUT}/th.json|--out|${OUT}/v2"
  "render|${scene}|--size|32x32|--frames|1.5:1.52:0.02|--out|${OUT}/r"
  "check|${scene}|--candidate|${OUT}/r/render_%04d.exr|--frames|1.5:1.52:0.02|--radiance|--out|${OUT}/c1"
  "pareto|${scene}|--size|32x32|--frames|1.5:1.52:0.02|--methods|planar,spherical|--scales|1,2|--repeats|1|--measures|alpha_rmse,popping,flip|--out|${OUT}/p"
  "scaling|--quick|--axes|pixels,triangles|--repeats|1|--out|${OUT}/s")
foreach(run IN LISTS runs)
  string(REPLACE "|" ";" args "${run}")
  execute_process(COMMAND ${SBV} ${args} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc GREATER 2)
    message(FATAL_ERROR "sbv ${run}: exit ${rc}\n${err}")
  endif()
endforeach()
file(GLOB thresholds ${SRC}/scenes/*/thresholds.json)
execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/results.schema.json
                        ${OUT}/v1/results.json ${OUT}/v2/results.json ${OUT}/c1/results.json RESULT_VARIABLE rc1)
execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/thresholds.schema.json
                        ${thresholds} ${OUT}/th.json RESULT_VARIABLE rc2)
execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/pareto.schema.json
                        ${OUT}/p/pareto.json RESULT_VARIABLE rc4)
execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/scaling.schema.json
                        ${OUT}/s/scaling.json RESULT_VARIABLE rc6)
if(NOT rc1 EQUAL 0 OR NOT rc2 EQUAL 0 OR NOT rc4 EQUAL 0 OR NOT rc6 EQUAL 0)
  message(FATAL_ERROR "files do not conform to report/schemas (see above)")
endif()
# Negative control: a drifted field must be caught.
file(READ ${OUT}/v1/results.json text)
string(REPLACE "\"nonfinite\":" "\"non_finite\":" text "${text}")
file(WRITE ${OUT}/drifted.json "${text}")
execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/results.schema.json ${OUT}/drifted.json
                RESULT_VARIABLE rc3 OUTPUT_QUIET)
if(rc3 EQUAL 0)
  message(FATAL_ERROR "the results schema accepted a renamed statistic field")
endif()
file(READ ${OUT}/p/pareto.json text)
string(REPLACE "\"fps\":" "\"frames_per_second\":" text "${text}")
file(WRITE ${OUT}/drifted_pareto.json "${text}")
execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/pareto.schema.json ${OUT}/drifted_pareto.json
                RESULT_VARIABLE rc5 OUTPUT_QUIET)
if(rc5 EQUAL 0)
  message(FATAL_ERROR "the pareto schema accepted a renamed field")
endif()
