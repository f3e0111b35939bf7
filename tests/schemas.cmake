# Every results.json sbv writes, in each mode, pareto.json, scaling.json,
# the thresholds files sbv baseline writes (of validate and of check)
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
  "scaling|--quick|--axes|pixels,triangles|--repeats|1|--out|${OUT}/s"
  "validate|${scene}|--size|16x16|--frames|1.5:1.56:0.02|--methods|planar|--shard|1/2|--reference-cache|${OUT}/cache|--out|${OUT}/sh1"
  "validate|${scene}|--size|16x16|--frames|1.5:1.56:0.02|--methods|planar|--shard|2/2|--reference-cache|${OUT}/cache|--out|${OUT}/sh2"
  "merge|${OUT}/sh2/results.json|${OUT}/sh1/results.json|--out|${OUT}/m"
  "baseline|${OUT}/v1|--out|${OUT}/baseline-validate.json"
  "baseline|${OUT}/c1|--out|${OUT}/baseline-check.json")
foreach(run IN LISTS runs)
  string(REPLACE "|" ";" args "${run}")
  execute_process(COMMAND ${SBV} ${args} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc GREATER 2)
    message(FATAL_ERROR "sbv ${run}: exit ${rc}\n${err}")
  endif()
endforeach()
# conform(SCHEMA FILE...) fails the test unless every FILE conforms.
function(conform schema)
  execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/${schema} ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "files do not conform to report/schemas/${schema} (see above)")
  endif()
endfunction()
file(GLOB thresholds ${SRC}/scenes/*/thresholds.json)
conform(results.schema.json ${OUT}/v1/results.json ${OUT}/v2/results.json ${OUT}/c1/results.json ${OUT}/sh1/results.json
        ${OUT}/sh2/results.json ${OUT}/m/results.json)
conform(thresholds.schema.json ${thresholds} ${OUT}/th.json ${OUT}/baseline-validate.json ${OUT}/baseline-check.json)
conform(pareto.schema.json ${OUT}/p/pareto.json)
conform(scaling.schema.json ${OUT}/s/scaling.json)
# Negative controls: a drifted field must be caught. drifted(FILE SCHEMA
# FROM TO) renames the key FROM to TO in FILE and expects SCHEMA to refuse it.
function(drifted file schema from to)
  file(READ ${file} text)
  string(REPLACE "\"${from}\":" "\"${to}\":" text "${text}")
  file(WRITE ${OUT}/drifted.json "${text}")
  execute_process(COMMAND ${PY} ${SRC}/report/schemas/validate_json.py ${SRC}/report/schemas/${schema} ${OUT}/drifted.json
                  RESULT_VARIABLE rc OUTPUT_QUIET)
  if(rc EQUAL 0)
    message(FATAL_ERROR "${schema} accepted ${from} renamed to ${to}")
  endif()
endfunction()
drifted(${OUT}/v1/results.json results.schema.json nonfinite non_finite)
drifted(${OUT}/p/pareto.json pareto.schema.json fps frames_per_second)
drifted(${OUT}/s/scaling.json scaling.schema.json median_seconds median)
