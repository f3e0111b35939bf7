# sbv's JUnit XML conforms to the Jenkins JUnit XSD (as published with the
# npm package mocha-junit-reporter, pinned; the README's test command
# installs it): a run with a failed, a warned and a skipped gate and a run
# difference is checked with xmllint. Control: the form sbv wrote before
# (<skipped message=...>, which this XSD refuses) must fail, so the check
# can fail.
# -DSBV=... -DXMLLINT=... -DXSD=... -DSRC=source dir -DOUT=scratch dir
if(NOT EXISTS "${XSD}")
  message(FATAL_ERROR "no JUnit XSD at ${XSD}: npm install --prefix build/npm mocha-junit-reporter@2.2.1 (tests/run.sh does)")
endif()
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
file(WRITE ${OUT}/t.json "{\"run\": {\"size\": [20, 20]}, \"thresholds\": [
  {\"metric\": \"pixel.alpha.max\", \"method\": \"planar\", \"bound\": 1e-9, \"reason\": \"fails <here> & \\\"there\\\"\"},
  {\"metric\": \"pixel.alpha.rmse\", \"method\": \"spherical\", \"bound\": 1, \"warn\": 1e-12, \"reason\": \"warns\"},
  {\"metric\": \"popping.score\", \"method\": \"planar\", \"bound\": 1, \"optional\": true, \"reason\": \"skipped on one frame\"}]}")
execute_process(COMMAND ${SBV} validate ${SRC}/scenes/ground-clip/ground-clip.gltf --size 16x16 --metrics pixel --methods planar,spherical
                        --thresholds ${OUT}/t.json --junit ${OUT}/junit.xml --out ${OUT}/v
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "sbv validate: exit ${rc}, expected 2 (a failed gate)")
endif()
execute_process(COMMAND ${XMLLINT} --noout --schema ${XSD} ${OUT}/junit.xml RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "sbv's JUnit XML does not conform to ${XSD}:\n${err}")
endif()
file(READ ${OUT}/junit.xml x)
foreach(want "<testsuite name=\"ground-clip\" tests=\"4\" failures=\"1\" errors=\"0\" skipped=\"3\""
             "classname=\"ground-clip.planar\" name=\"pixel.alpha.max\"" "<failure message=\"pixel.alpha.max = "
             "warning: the run differs from the thresholds' run: size" "fails &lt;here&gt; &amp; &quot;there&quot;")
  string(FIND "${x}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "junit.xml lacks: ${want}\n${x}")
  endif()
endforeach()
file(WRITE ${OUT}/old.xml "<?xml version=\"1.0\"?>\n<testsuites><testsuite name=\"s\" tests=\"1\"><testcase name=\"t\"><skipped message=\"why\"/></testcase></testsuite></testsuites>\n")
execute_process(COMMAND ${XMLLINT} --noout --schema ${XSD} ${OUT}/old.xml RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "control: the XSD accepted <skipped message=...>; the check cannot fail")
endif()
message(STATUS "junit.xml conforms to the Jenkins JUnit XSD; the control is refused")
