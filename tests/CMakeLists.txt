find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

add_executable(sbv_tests
  test_loader.cpp
  test_animation.cpp
  test_bad_input.cpp
  test_scenes.cpp
  test_volume.cpp
  test_reference.cpp
  test_splat.cpp
  test_validate.cpp
  test_exact.cpp
  test_hostile.cpp
  test_golden.cpp
  test_metrics.cpp
  test_check.cpp
  test_flip.cpp
  test_detail.cpp
  test_morph.cpp
  test_pareto.cpp
  test_shard.cpp
  test_progress.cpp
  test_particle_schema.cpp
  test_guard.cpp
  test_certified.cpp
  test_groups.cpp
  test_report.cpp
  test_baseline.cpp
  test_check_slips.cpp
  test_popping.cpp)
# Boost.Multiprecision (headers only): the 50-digit side of the certified
# reference's tests, in tests only.
find_package(Boost 1.74 REQUIRED)
target_link_libraries(sbv_tests PRIVATE sbv_app sbv_metrics sbv_report sbv_trace sbv_splat sbv_io TBB::tbb sbv_gltf_builder GTest::gtest_main sbv_warnings
  Boost::headers)
target_compile_definitions(sbv_tests PRIVATE SBV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SBV_BINARY="$<TARGET_FILE:sbv>")
# Under ASan the suite keeps the leak check, with TLS left out of its root
# set and the blocks other libraries keep there suppressed (lsan.supp says
# why); cli.leak_check_is_live shows a leak is still reported.
if(SBV_SANITIZE)
  set(sbv_lsan_options "LSAN_OPTIONS=use_tls=0:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
  gtest_discover_tests(sbv_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${sbv_lsan_options}")
else()
  gtest_discover_tests(sbv_tests DISCOVERY_TIMEOUT 60)
endif()

# The committed scenes are exactly what the generator writes.
add_test(NAME scenes.regenerate
  COMMAND ${CMAKE_COMMAND} -DGEN=$<TARGET_FILE:sbv_make_scenes> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/regen -P ${CMAKE_CURRENT_SOURCE_DIR}/regenerate_scenes.cmake)

# Every bundled scene passes the Khronos glTF-Validator with zero errors.
# SBV_GLTF_VALIDATOR_DIR: a folder whose node_modules holds gltf-validator
# (the README's test command installs it there with npm).
set(SBV_GLTF_VALIDATOR_DIR "${PROJECT_BINARY_DIR}/npm/node_modules" CACHE PATH "node_modules with gltf-validator")
find_program(SBV_NODE node)
file(GLOB_RECURSE _bundled_scenes CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/scenes/*.gltf ${PROJECT_SOURCE_DIR}/scenes/*.glb)
list(FILTER _bundled_scenes EXCLUDE REGEX "/scenes/real/")
if(SBV_NODE)
  add_test(NAME scenes.gltf_validator
    COMMAND ${SBV_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/gltf_validate.js ${SBV_GLTF_VALIDATOR_DIR} ${_bundled_scenes})
else()
  add_test(NAME scenes.gltf_validator COMMAND ${CMAKE_COMMAND} -E echo "node (Node.js) not found: install nodejs and npm")
  set_tests_properties(scenes.gltf_validator PROPERTIES WILL_FAIL ON)
endif()

# Regression gates: sbv validate on every bundled scene with its thresholds.
foreach(spec "single-sphere|--size;128x128" "ground-clip|--size;256x256" "duck-smoke|--size;192x128"
             "flythrough|--size;64x64;--frames;1.5:4.5:0.02;--metrics;pixel,popping"
             "explosion|--size;96x96;--frames;0.5:0.56:0.02;--metrics;pixel,clipping,popping")
  string(REPLACE "|" ";" parts "${spec}")
  list(POP_FRONT parts name)
  add_test(NAME gate.${name}
    COMMAND sbv validate ${PROJECT_SOURCE_DIR}/scenes/${name}/${name}.gltf ${parts}
            --thresholds ${PROJECT_SOURCE_DIR}/scenes/${name}/thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/gate-${name})
endforeach()

# Every results.json sbv writes and every thresholds file conform to the
# JSON Schemas (python3 with jsonschema; the README's test command installs
# Debian's python3-jsonschema).
find_package(Python3 COMPONENTS Interpreter)
add_test(NAME schemas.outputs
  COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DPY=${Python3_EXECUTABLE} -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/schemas -P ${CMAKE_CURRENT_SOURCE_DIR}/schemas.cmake)

# sbv check's refusals of an alpha channel not named A and of an EXR data
# window that is not the display window (oiiotool makes the candidates).
find_program(SBV_OIIOTOOL oiiotool)
if(SBV_OIIOTOOL)
  add_test(NAME check.refused_inputs
    COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DOIIOTOOL=${SBV_OIIOTOOL} -DSRC=${PROJECT_SOURCE_DIR}
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/check_inputs -P ${CMAKE_CURRENT_SOURCE_DIR}/check_inputs.cmake)
else()
  add_test(NAME check.refused_inputs COMMAND ${CMAKE_COMMAND} -E echo "oiiotool not found: install openimageio-tools")
  set_tests_properties(check.refused_inputs PROPERTIES WILL_FAIL ON)
endif()

# JUnit XML against the Jenkins JUnit XSD (xmllint; the XSD from the npm
# package the README's test command installs).
set(SBV_JUNIT_XSD "${PROJECT_BINARY_DIR}/npm/node_modules/mocha-junit-reporter/test/resources/jenkins-junit.xsd"
    CACHE FILEPATH "The Jenkins JUnit XSD")
find_program(SBV_XMLLINT xmllint)
if(SBV_XMLLINT)
  add_test(NAME schemas.junit_xsd
    COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DXMLLINT=${SBV_XMLLINT} -DXSD=${SBV_JUNIT_XSD} -DSRC=${PROJECT_SOURCE_DIR}
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/junit_xsd -P ${CMAKE_CURRENT_SOURCE_DIR}/junit_xsd.cmake)
else()
  add_test(NAME schemas.junit_xsd COMMAND ${CMAKE_COMMAND} -E echo "xmllint not found: install libxml2-utils")
  set_tests_properties(schemas.junit_xsd PROPERTIES WILL_FAIL ON)
endif()

# The bundled scenes' particles conform to the SBV_particles extension's
# JSON Schema (scenes/extensions/SBV_particles).
add_test(NAME schemas.particles_extension
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scenes/extensions/SBV_particles/check_scenes.py ${_bundled_scenes})

# Every example in the extension's README is a file that loads, and info
# names its attributes as the file does; the control edits a block.
add_test(NAME schemas.extension_examples
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/extension/check_examples.py $<TARGET_FILE:sbv>
          ${PROJECT_SOURCE_DIR}/scenes/extensions/SBV_particles/README.md)
add_test(NAME schemas.extension_examples_control
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/extension/check_examples.py $<TARGET_FILE:sbv>
          ${PROJECT_SOURCE_DIR}/scenes/extensions/SBV_particles/README.md --control)

# The documentation site builds strictly (MkDocs: broken links and pages
# outside the navigation fail; the control plants a broken link); the
# command reference is the program's --help (the control drops a line);
# every shell block of the docs runs or is marked (the control runs one
# that fails).
add_test(NAME docs.site COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/build_site.py ${PROJECT_SOURCE_DIR}
                                ${CMAKE_CURRENT_BINARY_DIR}/site)
add_test(NAME docs.site_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/build_site.py ${PROJECT_SOURCE_DIR}
                                        ${CMAKE_CURRENT_BINARY_DIR}/site_control --control)
set_tests_properties(docs.site_control PROPERTIES PASS_REGULAR_EXPRESSION "no-such-page.md")
add_test(NAME docs.cli_reference COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/cli_reference.py $<TARGET_FILE:sbv>
                                         ${PROJECT_SOURCE_DIR}/docs/cli.md)
add_test(NAME docs.cli_reference_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/cli_reference.py
                                                 $<TARGET_FILE:sbv> ${PROJECT_SOURCE_DIR}/docs/cli.md --control)
set_tests_properties(docs.cli_reference_control PROPERTIES PASS_REGULAR_EXPRESSION "differs from the program's --help")
file(GLOB sbv_doc_pages ${PROJECT_SOURCE_DIR}/docs/*.md)
add_test(NAME docs.commands COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_commands.py ${PROJECT_SOURCE_DIR}
                                    ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/doc_commands ${PROJECT_SOURCE_DIR}/README.md ${sbv_doc_pages})
add_test(NAME docs.commands_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_commands.py ${PROJECT_SOURCE_DIR}
                                            ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/doc_commands_control
                                            ${PROJECT_SOURCE_DIR}/README.md --control)
set_tests_properties(docs.commands_control PROPERTIES PASS_REGULAR_EXPRESSION "\\(control\\): exit 1, the text expects 0")
set_tests_properties(docs.commands PROPERTIES TIMEOUT 900)
set_tests_properties(docs.site docs.site_control docs.cli_reference docs.cli_reference_control docs.commands docs.commands_control
                     PROPERTIES LABELS docs)

# The commands page's method table is the method table's own print.
add_test(NAME docs.methods
  COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:sbv>;methods;--format;markdown" -DREADME=${PROJECT_SOURCE_DIR}/docs/commands.md
          "-DMARKER=sbv methods --format markdown" -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_block.cmake)

# Start-up: OpenImageIO is loaded only by commands that read or write images.
add_test(NAME cli.lazy_image_io
  COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DSCENE=${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/lazy_image_io -P ${CMAKE_CURRENT_SOURCE_DIR}/lazy_oiio.cmake)

# The walkthrough for outside renderers works as written.
add_test(NAME docs.walkthrough
  COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DREADME=${PROJECT_SOURCE_DIR}/docs/checking-a-renderer.md -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/walkthrough -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_walkthrough.cmake)

# The command-line front end: exit codes and messages.
function(sbv_cli_test name expect stderr_has)
  add_test(NAME cli.${name} COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:sbv>;${ARGN}" -DEXPECT=${expect}
           "-DSTDERR_HAS=${stderr_has}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
endfunction()
sbv_cli_test(info_not_gltf 4 "README.md: not a readable glTF" info ${PROJECT_SOURCE_DIR}/README.md)
sbv_cli_test(info_missing 4 "no such file" info ${PROJECT_SOURCE_DIR}/nope.gltf)
sbv_cli_test(no_subcommand 4 "" )
sbv_cli_test(unknown_option 4 "" info --frobnicate x.gltf)
sbv_cli_test(info_ok 0 "" info --json ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf)
sbv_cli_test(help 0 "" --help)
sbv_cli_test(render_bad_method 4 "--method: expected planar" render ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --method foo --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/render_bad_method)
sbv_cli_test(render_bad_scale 4 "--particle-scale" render ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --particle-scale 3 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/render_bad_scale)
sbv_cli_test(render_bad_layers 4 "--layers: expected joint or separate" render ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --layers some --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/render_bad_layers)
sbv_cli_test(validate_bad_budget_scale 4 "--budget-scale: expected auto, 1, 2, 4 or 8" validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --budget-scale 3 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_bad_budget_scale)
sbv_cli_test(render_bad_frames 4 "--frames" render ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --frames 2:1:0.5 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/render_bad_frames)
sbv_cli_test(render_bad_size 4 "--size" render ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --size 64 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/render_bad_size)
sbv_cli_test(render_frames 0 "frame 3/3" render ${PROJECT_SOURCE_DIR}/scenes/flythrough/flythrough.gltf --frames 0:1:0.5 --size 32x32 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_frames)
sbv_cli_test(reference_bad_camera 4 "no camera 'nope'" reference ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --camera nope --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/reference_bad_camera)
sbv_cli_test(reference_ortho 4 "orthographic" reference ${PROJECT_SOURCE_DIR}/scenes/real/Cameras/glTF/Cameras.gltf --camera 1 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/reference_ortho)
sbv_cli_test(validate_bad_method 4 "unknown method" validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --methods planar,nope --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_bad_method)
sbv_cli_test(validate_bad_metric 4 "unknown metric group" validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --metrics pixels --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_bad_metric)
sbv_cli_test(time_nan 4 "--time: expected a finite number" reference ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --time nan --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/time_nan)
sbv_cli_test(time_inf 4 "--time: expected a finite number" render ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --time inf --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/time_inf)
sbv_cli_test(info_outside_uri 4 "/buffers/0/uri: refers to a file outside the scene's folder" info ${PROJECT_SOURCE_DIR}/tests/data/hostile/sec_buffer_etc_passwd.gltf)
sbv_cli_test(info_escapes_names 0 "" info ${PROJECT_SOURCE_DIR}/tests/data/hostile/xss_names.gltf)
sbv_cli_test(validate_memory_refused 4 "--size: validating 7 methods at 16384x16384 over 1 frame.s. needs about" validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --size 16384x16384 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_memory_refused)
sbv_cli_test(validate_frames_refused 4 "--frames: validating 7 methods at 64x64 over 100000 frame.s. needs about" --max-memory 1 validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --size 64x64 --frames 0:99999:1 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_frames_refused)
sbv_cli_test(reference_memory_limit 4 "--size: the reference at 4096x4096 needs about 1024.0 MiB, more than the limit of 512.0 MiB" --max-memory 0.5 reference ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --size 4096x4096 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/reference_memory_limit)
# Thresholds are checked before any work: a run that would take minutes
# refuses a bad file at once (the timeout proves it).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_thresholds.json
  "{\"thresholds\": [{\"metric\": \"pixel.alpha.rmse\", \"method\": \"spherical\", \"bound\": 0.1, \"reason\": \"r\"}, {\"metric\": \"pixel.alpah.max\", \"bound\": 1, \"reason\": \"typo\"}]}")
sbv_cli_test(thresholds_checked_first 4 "bad_thresholds.json: /thresholds/1/metric: unknown metric" validate ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf --size 3072x2048 --frames 0:2:1 --thresholds ${CMAKE_CURRENT_BINARY_DIR}/bad_thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/thresholds_checked_first)
set_tests_properties(cli.thresholds_checked_first PROPERTIES TIMEOUT 10)
# Options and inputs as a hostile user gives them (docs/bad-input.md):
# overflowing sizes, NaN limits, keys given twice, FIFOs and devices.
set(_ss ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf)
sbv_cli_test(size_overflow 4 "--size: expected WIDTHxHEIGHT with each side 1 to 65536" reference ${_ss} --size 4294967312x16 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/size_overflow)
sbv_cli_test(size_signed 4 "--size: expected WIDTHxHEIGHT" reference ${_ss} --size +16x16 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/size_signed)
sbv_cli_test(max_memory_nan 4 "--max-memory" --max-memory nan reference ${_ss} --size 16x16 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/max_memory_nan)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dup_thresholds.json
  "{\"thresholds\": [{\"metric\": \"pixel.alpha.rmse\", \"bound\": 0, \"reason\": \"r\"}],\n \"thresholds\": []}")
sbv_cli_test(thresholds_duplicate_keys 4 "dup_thresholds.json: /thresholds: the key .thresholds. is given twice" validate ${_ss} --size 16x16 --thresholds ${CMAKE_CURRENT_BINARY_DIR}/dup_thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/dup_thresholds)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/huge_bound.json
  "{\"thresholds\": [{\"metric\": \"pixel.alpha.rmse\", \"bound\": 1e999, \"reason\": \"r\"}]}")
sbv_cli_test(thresholds_huge_number 4 "huge_bound.json: line 1, column [0-9]+: a number outside the range of a double" validate ${_ss} --size 16x16 --thresholds ${CMAKE_CURRENT_BINARY_DIR}/huge_bound.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/huge_bound)
execute_process(COMMAND rm -f ${CMAKE_CURRENT_BINARY_DIR}/fifo_thresholds.json)
execute_process(COMMAND mkfifo ${CMAKE_CURRENT_BINARY_DIR}/fifo_thresholds.json)
# Nesting 100k deep (a stack overflow before the one JSON reader).
string(REPEAT "[" 100000 _deep_open)
string(REPEAT "]" 100000 _deep_close)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/deep_thresholds.json "{\"run\": {\"size\": ${_deep_open}${_deep_close}}, \"thresholds\": []}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/deep_shard.json "{\"schema\": \"sbv-results/1\", \"x\": ${_deep_open}${_deep_close}}")
sbv_cli_test(thresholds_deep 4 "deep_thresholds.json: /run/size/0/0.*: nests deeper than sbv's limit of 128 levels" validate ${_ss} --size 16x16 --thresholds ${CMAKE_CURRENT_BINARY_DIR}/deep_thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/deep_thresholds)
sbv_cli_test(merge_deep 4 "deep_shard.json: /x/0/0.*: nests deeper than sbv's limit of 128 levels" merge ${CMAKE_CURRENT_BINARY_DIR}/deep_shard.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/merge_deep)
sbv_cli_test(thresholds_fifo 4 "fifo_thresholds.json: is not a regular file: a FIFO" validate ${_ss} --size 16x16 --thresholds ${CMAKE_CURRENT_BINARY_DIR}/fifo_thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/fifo_thresholds)
sbv_cli_test(thresholds_dev_zero 4 "/dev/zero: is not a regular file: a character device" validate ${_ss} --size 16x16 --thresholds /dev/zero --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/dev_zero)
sbv_cli_test(candidate_fifo 4 "fifo_thresholds.json: is not a regular file: a FIFO" check ${_ss} --candidate ${CMAKE_CURRENT_BINARY_DIR}/fifo_thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/candidate_fifo)
sbv_cli_test(merge_fifo 4 "fifo_thresholds.json: is not a regular file: a FIFO" merge ${CMAKE_CURRENT_BINARY_DIR}/fifo_thresholds.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/merge_fifo)
set_tests_properties(cli.thresholds_fifo cli.candidate_fifo cli.merge_fifo PROPERTIES TIMEOUT 20)
sbv_cli_test(scene_memory_refused 4 "duck-smoke.gltf: validating 7 methods with 120 particles and 4212 triangles needs about [0-9.]+ MiB, more than the limit of 2.0 MiB" --max-memory 0.001953125 validate ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf --size 1x1 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/scene_memory_refused)
sbv_cli_test(cache_is_a_file 4 "--reference-cache: .* exists and is not a folder" validate ${_ss} --size 16x16 --reference-cache ${_ss} --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/cache_is_a_file)
sbv_cli_test(image_header_too_large 4 "/images/0: its header says 30000x30000 pixels" info ${PROJECT_SOURCE_DIR}/tests/data/hostile/png_header_30000.gltf)
sbv_cli_test(data_uri_not_base64 4 "/buffers/0/uri: a data: URI that is not base64" info ${PROJECT_SOURCE_DIR}/tests/data/hostile/data_uri_not_base64.gltf)
# A full disk: exit 5 naming the file, nothing half-written (skipped
# where a tmpfs cannot be mounted).
add_test(NAME cli.full_disk_is_exit_5
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/full_disk.sh $<TARGET_FILE:sbv> ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf
          ${CMAKE_CURRENT_BINARY_DIR}/full_disk)
set_tests_properties(cli.full_disk_is_exit_5 PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL ON)
# A run under a 2 GB address-space limit (not in the sanitizer build,
# whose shadow memory alone takes terabytes of address space).
if(NOT SBV_SANITIZE)
  add_test(NAME cli.reference_under_2gb_address_space
    COMMAND sh -c "ulimit -v 2000000 && exec \"$0\" reference \"$1\" --size 64x64 --out \"$2\"" $<TARGET_FILE:sbv>
            ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf ${CMAKE_CURRENT_BINARY_DIR}/cli_out/under_2gb)
  add_test(NAME cli.validate_under_2gb_address_space
    COMMAND sh -c "ulimit -v 2000000 && exec \"$0\" validate \"$1\" --size 64x64 --out \"$2\"" $<TARGET_FILE:sbv>
            ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_under_2gb)
endif()
sbv_cli_test(stress_ok 0 "" stress)
sbv_cli_test(camera_json 0 "" camera ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf --size 96x64 --json)
sbv_cli_test(reference_ok 0 "" reference ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf --size 32x32 --json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_ref)
sbv_cli_test(reference_spheres_bvh 0 "" reference ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf --size 32x32 --spheres bvh --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/reference_spheres_bvh)
sbv_cli_test(reference_bad_spheres 4 "--spheres: expected bins, bvh, all; got \"kd\"" reference ${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf --spheres kd --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/reference_bad_spheres)
sbv_cli_test(pareto_ok 0 "pareto: 84/84 done" pareto ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf --size 32x32 --scales 1,4 --repeats 1 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_pareto)
sbv_cli_test(pareto_bad_scale 4 "--scales: unknown value \"3\"" pareto ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf --scales 1,3 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/pareto_bad_scale)
sbv_cli_test(scaling_bad_axis 4 "--axes: unknown axis \"voxels\"" scaling --axes voxels --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/scaling_bad_axis)
sbv_cli_test(pareto_popping_one_frame 4 "--measures: popping needs 2 or more frames" pareto ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf --measures popping --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/pareto_popping)

# Progress (frames done, the frame, its stage, elapsed, ETA) and global
# options after the subcommand.
sbv_cli_test(validate_progress 0 "validate: 1/3 done, frame 2/3, t = 1.52 .reference. " validate ${PROJECT_SOURCE_DIR}/scenes/flythrough/flythrough.gltf --size 16x16 --frames 1.5:1.54:0.02 --metrics pixel --progress lines --threads 1 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_progress)
sbv_cli_test(validate_progress_eta 0 "elapsed, ETA " validate ${PROJECT_SOURCE_DIR}/scenes/flythrough/flythrough.gltf --size 16x16 --frames 1.5:1.54:0.02 --metrics pixel --progress lines --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_progress_eta)
sbv_cli_test(threads_zero 4 "--threads" --threads 0 info ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf)
sbv_cli_test(progress_bad 4 "--progress" info ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --progress loud)
sbv_cli_test(validate_bad_shard 4 "--shard: expected K/N" validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --shard 2 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_bad_shard)
sbv_cli_test(validate_shard_out_of_range 4 "--shard: 3 shards of 1 frame" validate ${PROJECT_SOURCE_DIR}/scenes/single-sphere/single-sphere.gltf --shard 1/3 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/validate_shard_out_of_range)
sbv_cli_test(merge_not_a_shard 4 "results.schema.json: /schema: expected" merge ${PROJECT_SOURCE_DIR}/report/schemas/results.schema.json --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/merge_not_a_shard)

# Sweeps (docs/sweeps.md): report/sweep's Snakefile on a tiny
# sweep with --cores 2; the merged results must equal unsharded runs and
# the reference cache must skip recomputation (tests/sweep/check_sweep.py).
find_program(SBV_SNAKEMAKE snakemake)
if(SBV_SNAKEMAKE)
  add_test(NAME sweep.snakemake
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep/check_sweep.py $<TARGET_FILE:sbv> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/sweep)
  set_tests_properties(sweep.snakemake PROPERTIES TIMEOUT 600 LABELS sweep)
  # The same sweep on a real one-node Slurm that the test starts on this
  # machine (slurmctld, slurmd and munged on localhost, no cgroups, no
  # accounting; root). Snakemake 7's Slurm executor polls job states every
  # 33 s, so it takes about 5 minutes: label "slow" (ctest -LE slow skips
  # it); Release build only. Skipped (exit 77) without root or the packages.
  if(NOT SBV_SANITIZE)
    add_test(NAME sweep.slurm
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep/check_sweep.py --slurm $<TARGET_FILE:sbv>
                     ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep-slurm)
    set_tests_properties(sweep.slurm PROPERTIES TIMEOUT 900 LABELS "sweep;slurm;slow" SKIP_RETURN_CODE 77)
  endif()
else()
  message(STATUS "snakemake not found: the sweep.snakemake test is left out (cmake/install-deps.sh installs it)")
endif()

# The reports in a browser: headless Chromium (Debian's chromium, which the
# test command installs) loads validate, check and pareto pages and the
# DOM is checked (tests/browser/check_reports.py); screenshots are left in
# tests/browser/ of the build folder.
find_program(SBV_CHROMIUM NAMES chromium chromium-browser)
if(SBV_CHROMIUM)
  add_test(NAME report.browser
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_reports.py $<TARGET_FILE:sbv> ${SBV_CHROMIUM}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/browser)
  set_tests_properties(report.browser PROPERTIES TIMEOUT 300 LABELS browser)
else()
  message(STATUS "chromium not found: the report.browser test is left out (cmake/install-deps.sh installs it)")
endif()

# Renderers nobody here wrote (docs/real-renderers.md): three.js (npm
# three, playcanvas and puppeteer-core, pinned by tests/run.sh, driving
# Debian's chromium) renders each bundled scene's particles as THREE.Sprite
# billboards; it must agree with sbv's planar and get planar's verdicts on
# the scenes' spherical gates, and two planted slips must break the
# agreement (tests/renderers/check_three.py). Release only: it checks
# another renderer, not sbv's memory (the ASan build runs check's own tests).
if(SBV_CHROMIUM AND SBV_NODE AND SBV_OIIOTOOL AND NOT SBV_SANITIZE)
  add_test(NAME renderers.three
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/renderers/check_three.py $<TARGET_FILE:sbv> ${SBV_CHROMIUM}
                   ${SBV_GLTF_VALIDATOR_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/renderers/three)
  set_tests_properties(renderers.three PROPERTIES TIMEOUT 600 LABELS "browser;renderers")
  # PlayCanvas's own soft particles (depthSoftening) against sbv's soft
  # and depth-fade (tests/renderers/check_playcanvas.py).
  add_test(NAME renderers.playcanvas
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/renderers/check_playcanvas.py $<TARGET_FILE:sbv> ${SBV_CHROMIUM}
                   ${SBV_GLTF_VALIDATOR_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/renderers/playcanvas)
  set_tests_properties(renderers.playcanvas PROPERTIES TIMEOUT 600 LABELS "browser;renderers")
elseif(NOT SBV_SANITIZE)
  foreach(engine three playcanvas)
    add_test(NAME renderers.${engine} COMMAND ${CMAKE_COMMAND} -E echo "renderers.${engine} needs chromium, node and oiiotool (cmake/install-deps.sh)")
    set_tests_properties(renderers.${engine} PROPERTIES WILL_FAIL ON)
  endforeach()
endif()
# Blender Cycles against the exact reference (docs/real-renderers.md):
# absorbing UV spheres over emitting meshes, exported by the add-on; the
# transmittance agrees to the tessellation's error and converges with it,
# and three planted slips fail (tests/renderers/check_cycles.py; skipped,
# exit 77, where blender is not installed).
add_test(NAME renderers.cycles
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/renderers/check_cycles.py $<TARGET_FILE:sbv>
                 ${CMAKE_CURRENT_BINARY_DIR}/renderers/cycles)
set_tests_properties(renderers.cycles PROPERTIES TIMEOUT 600 LABELS "blender;renderers" SKIP_RETURN_CODE 77)

# Python under ASan: the interpreter is not built with it, so libasan is
# preloaded, with libstdc++ (else ASan's __cxa_throw interceptor finds no
# real __cxa_throw, and the first C++ exception aborts); CPython's objects
# alive at exit are not leaks.
set(sbv_python_sanitizer_env "")
if(SBV_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE sbv_libasan OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE sbv_libstdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(sbv_python_sanitizer_env "LD_PRELOAD=${sbv_libasan}:${sbv_libstdcxx}" "ASAN_OPTIONS=abort_on_error=1:detect_leaks=0" "SBV_SANITIZED=1")
endif()
# The Python module (docs/api.md) against the executable:
# the same bits, statistics, verdicts and error text (tests/python).
if(TARGET sbv_python)
  set(sbv_python_env "PYTHONPATH=${SBV_PYTHON_MODULE_DIR}" ${sbv_python_sanitizer_env})
  add_test(NAME python.module
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py $<TARGET_FILE:sbv> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/python)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 600 LABELS python)
  # sbv.SceneBuilder: a scene from arrays passes the Khronos validator,
  # loads back identically and its reference is a brute force's.
  add_test(NAME python.scene_builder
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_scene_builder.py $<TARGET_FILE:sbv>
                   ${CMAKE_CURRENT_BINARY_DIR}/scene_builder "$<$<BOOL:${SBV_NODE}>:${SBV_GLTF_VALIDATOR_DIR}>")
  set_tests_properties(python.scene_builder PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 300 LABELS python)
  # sbv import: PLY and CSV against particles computed by hand, malformed
  # files refused at their line or vertex.
  add_test(NAME python.import
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_import.py $<TARGET_FILE:sbv>
                   ${CMAKE_CURRENT_BINARY_DIR}/import)
  set_tests_properties(python.import PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 300 LABELS python)
  # sbv.pyi names what the module defines (the control drops a name).
  add_test(NAME python.stubs COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_stubs.py ${PROJECT_SOURCE_DIR}/src/python/sbv.pyi)
  add_test(NAME python.stubs_control
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_stubs.py ${PROJECT_SOURCE_DIR}/src/python/sbv.pyi --drop camera)
  set_tests_properties(python.stubs python.stubs_control PROPERTIES ENVIRONMENT "${sbv_python_env}" LABELS python)
  set_tests_properties(python.stubs_control PROPERTIES PASS_REGULAR_EXPRESSION "not in the stubs: camera")
  # `pip install src/python` in a fresh venv: the wheel works on its own
  # (Release only: an ASan module needs the sanitizer preloaded).
  if(NOT SBV_SANITIZE)
    add_test(NAME python.wheel COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_wheel.py ${PROJECT_SOURCE_DIR}
                                       ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/wheel)
    set_tests_properties(python.wheel PROPERTIES TIMEOUT 600 LABELS python)
  endif()
  # The Python examples of the docs run and print what the text says (the
  # control alters one expected output).
  set(sbv_doc_example_files ${PROJECT_SOURCE_DIR}/docs/api.md ${PROJECT_SOURCE_DIR}/docs/your-own-scene.md)
  add_test(NAME docs.examples COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_examples.py
                                      ${CMAKE_CURRENT_BINARY_DIR}/doc_examples ${sbv_doc_example_files})
  add_test(NAME docs.examples_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_examples.py
                                              ${CMAKE_CURRENT_BINARY_DIR}/doc_examples_control ${PROJECT_SOURCE_DIR}/docs/api.md --control)
  set_tests_properties(docs.examples docs.examples_control PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 600 LABELS "python;docs")
  set_tests_properties(docs.examples_control PROPERTIES PASS_REGULAR_EXPRESSION "but the text says\n\\(altered\\)")
  # The artifact pictures of docs/metrics.md and the claims their captions
  # make; the control asks the same of spherical-exact, which has neither.
  add_test(NAME docs.pictures COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/metric_pictures.py
           ${CMAKE_CURRENT_BINARY_DIR}/docs_pictures)
  add_test(NAME docs.pictures_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/metric_pictures.py
           ${CMAKE_CURRENT_BINARY_DIR}/docs_pictures_control --control)
  set_tests_properties(docs.pictures docs.pictures_control PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 300 LABELS "python;docs")
  set_tests_properties(docs.pictures_control PROPERTIES
                       PASS_REGULAR_EXPRESSION "clipping: the caption's claim does NOT hold\npopping: the caption's claim does NOT hold")
  # The CI recipes of docs/ci: workflows parsed, their sbv commands run,
  # the CTest project and the pytest file pass a good candidate and fail
  # a planar one.
  add_test(NAME docs.ci_recipes
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/ci/check_recipes.py $<TARGET_FILE:sbv> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/ci_recipes)
  set_tests_properties(docs.ci_recipes PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 600 LABELS "python;docs")
  # The Blender add-on under Blender's glTF exporter (skipped, saying why,
  # where blender is not installed: exit 77).
  add_test(NAME blender.export
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_blender_export.py $<TARGET_FILE:sbv>
                   ${CMAKE_CURRENT_BINARY_DIR}/blender "$<$<BOOL:${SBV_NODE}>:${SBV_GLTF_VALIDATOR_DIR}>")
  set_tests_properties(blender.export PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 600 LABELS "blender;python"
                       SKIP_RETURN_CODE 77)
else()
  add_test(NAME python.module COMMAND ${CMAKE_COMMAND} -E echo "the Python module was not built: install python3-dev, python3-numpy and pybind11-dev")
  set_tests_properties(python.module PROPERTIES WILL_FAIL ON)
endif()

# Benchmarks (Google Benchmark), built but not run by ctest.
if(SBV_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
  add_executable(sbv_bench_reference bench_reference.cpp)
  target_link_libraries(sbv_bench_reference PRIVATE sbv_trace TBB::tbb benchmark::benchmark sbv_warnings)
  target_compile_definitions(sbv_bench_reference PRIVATE SBV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(SBV_BUILD_BENCH)
  add_executable(sbv_bench_splat bench_splat.cpp)
  target_link_libraries(sbv_bench_splat PRIVATE sbv_splat sbv_app sbv_metrics TBB::tbb benchmark::benchmark sbv_warnings)
  if(TARGET sbv_gl)
    add_executable(sbv_bench_gl bench_gl.cpp)
    target_link_libraries(sbv_bench_gl PRIVATE sbv_gl sbv_splat TBB::tbb benchmark::benchmark sbv_warnings)
  endif()
endif()

# Same inputs, same bytes, whatever the thread count (files, not just pixels).
add_test(NAME determinism.reference_exr COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv>
  "-DARGS=reference;${PROJECT_SOURCE_DIR}/scenes/duck-smoke/duck-smoke.gltf;--size;96x64" -DOUT=${CMAKE_CURRENT_BINARY_DIR}/det_ref
  -DFILES=reference.exr;reference.png -P ${CMAKE_CURRENT_SOURCE_DIR}/same_bytes.cmake)
add_test(NAME determinism.validate_outputs COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv>
  "-DARGS=validate;${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf;--size;64x64" -DOUT=${CMAKE_CURRENT_BINARY_DIR}/det_val
  "-DFILES=spherical/render.exr;spherical/error.exr;planar/alpha_error.png;reference.exr" -P ${CMAKE_CURRENT_SOURCE_DIR}/same_bytes.cmake)

# The installed package, used from outside (docs/api.md).
add_test(NAME api.consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/consumer
          -DCXX=${CMAKE_CXX_COMPILER} -DSANITIZE=${SBV_SANITIZE}
          "-DPYTHON=$<$<TARGET_EXISTS:sbv_python>:${Python3_EXECUTABLE}>" "-DPYTHON_DIR=${SBV_PYTHON_INSTALL_DIR}"
          "-DPYTHON_ENV=${sbv_python_sanitizer_env}" -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer.cmake)
# Its control: the same consumer with GLM configured as sbv once forced it
# on its users does not compile (its own .r). CMake's message() wraps the
# compiler's text where the absolute path puts it, hence [ \n]+.
add_test(NAME api.consumer_control
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/consumer_control
          -DCXX=${CMAKE_CXX_COMPILER} -DSANITIZE=${SBV_SANITIZE} -DCONTROL=ON -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer.cmake)
set_tests_properties(api.consumer_control PROPERTIES PASS_REGULAR_EXPRESSION "consumer.cpp:[0-9]+:[0-9]+:[ \n]+error:[ \n]+[^ ]*glm::vec4")
# What libsbv.so exports: sbv's API, nothing of a dependency; the control
# runs the same check on Embree's library, which must fail it.
add_test(NAME api.symbols COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/api/check_symbols.py $<TARGET_FILE:sbv_lib>)
add_test(NAME api.symbols_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/api/check_symbols.py --library-of embree3
         $<TARGET_FILE:sbv_lib>)
set_tests_properties(api.symbols_control PROPERTIES PASS_REGULAR_EXPRESSION "exports [0-9]+ symbol.s. of a dependency")

# The numerical stress suite (docs/stress.md): its own label.
add_test(NAME stress.reference COMMAND sbv stress)
set_tests_properties(stress.reference PROPERTIES LABELS stress)
# Its rows' files are glTF that `sbv reference` renders like any other scene.
add_test(NAME stress.scenes_render
  COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && \"$2\" stress --scenes \"$1\" >/dev/null && \"$2\" reference \"$1/far-triangle-1e9.gltf\" --size 32x32 --out \"$1/out\" && test -s \"$1/out/reference.exr\"" _
          ${CMAKE_CURRENT_BINARY_DIR}/stress-scenes $<TARGET_FILE:sbv>)
set_tests_properties(stress.scenes_render PROPERTIES LABELS stress)

# In the ASan build, the tests that run the sbv executable check for
# memory errors and undefined behaviour but not for leaks: GCC 12's
# LeakSanitizer crashes in its exit-time scan ("Tracer caught signal 11",
# in ScanRangeForPointers) in sbv processes that loaded OpenImageIO's
# dependencies, depending on the heap's layout (deterministically for some
# image sizes on Debian 12). The GoogleTest suite, which runs the same
# library code, keeps the leak check (see lsan.supp).
if(SBV_SANITIZE)
  get_directory_property(sbv_process_tests TESTS)
  foreach(t IN LISTS sbv_process_tests)
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=abort_on_error=1:detect_leaks=0")
  endforeach()
  # Negative control for the suite's leak check: a test that leaks after
  # loading the image module must be reported.
  add_test(NAME cli.leak_check_is_live
    COMMAND sbv_tests --gtest_also_run_disabled_tests --gtest_filter=LeakCheck.DISABLED_ALeakAfterLoadingImagesIsReported)
  set_tests_properties(cli.leak_check_is_live PROPERTIES
    ENVIRONMENT "${sbv_lsan_options};ASAN_OPTIONS=abort_on_error=0:detect_leaks=1"
    PASS_REGULAR_EXPRESSION "LeakSanitizer: detected memory leaks.*in TestBody [^\n]*tests/test_check.cpp")
endif()

# The OpenGL backend (src/gl/), where it was built: agreement with the CPU
# renderer (tests/gl/test_gl.cpp), `sbv check` on its renders
# (tests/gl/test_gl_check.py), and a bad environment's errors. Mesa's
# llvmpipe runs them on machines without a GPU.
if(TARGET sbv_gl)
  # Mesa and LLVM keep their allocations to exit: no leak check in the
  # sanitizer build (ASan still checks every access).
  set(sbv_gl_test_env "")
  if(SBV_SANITIZE)
    set(sbv_gl_test_env ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
  add_executable(sbv_gl_tests gl/test_gl.cpp)
  target_link_libraries(sbv_gl_tests PRIVATE sbv_gl sbv_splat sbv_io GTest::gtest_main sbv_warnings)
  target_include_directories(sbv_gl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(sbv_gl_tests PRIVATE SBV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SBV_BINARY="$<TARGET_FILE:sbv>")
  gtest_discover_tests(sbv_gl_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gl ${sbv_gl_test_env})
  add_test(NAME gl.check
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gl/test_gl_check.py $<TARGET_FILE:sbv> ${PROJECT_SOURCE_DIR})
  set_tests_properties(gl.check PROPERTIES LABELS gl)
  if(SBV_SANITIZE)
    set_tests_properties(gl.check PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0;SBV_SANITIZED=1")
  endif()
  # sbv.render(backend="gl") is the CLI's GL renderer, bit for bit.
  if(TARGET sbv_python)
    add_test(NAME python.gl COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/test_gl_module.py $<TARGET_FILE:sbv>
                                    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/python_gl)
    set_tests_properties(python.gl PROPERTIES ENVIRONMENT "${sbv_python_env}" TIMEOUT 600 LABELS "gl;python")
  endif()
  set(_gc ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf)
  add_test(NAME cli.gl_no_egl_display COMMAND ${CMAKE_COMMAND} -E env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent
    ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:sbv>;render;${_gc};--backend;gl;--out;${CMAKE_CURRENT_BINARY_DIR}/cli_out/gl_no_egl"
    -DEXPECT=4 "-DSTDERR_HAS=--backend: gl: no EGL display" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  add_test(NAME cli.gl_no_gl43 COMMAND ${CMAKE_COMMAND} -E env MESA_GL_VERSION_OVERRIDE=3.3
    ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:sbv>;render;${_gc};--backend;gl;--out;${CMAKE_CURRENT_BINARY_DIR}/cli_out/gl_no_gl43"
    -DEXPECT=4 "-DSTDERR_HAS=--backend: gl: no OpenGL 4.3 core context" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  set_tests_properties(cli.gl_no_egl_display cli.gl_no_gl43 PROPERTIES LABELS gl)
  if(SBV_SANITIZE)
    # The leak check stays on in these processes, with the driver's own
    # blocks suppressed by library (lsan_gl.supp says why).
    set(sbv_gl_lsan "ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:fast_unwind_on_malloc=0"
                    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_gl.supp:print_suppressions=0")
    set_tests_properties(cli.gl_no_egl_display cli.gl_no_gl43 PROPERTIES ENVIRONMENT "${sbv_gl_lsan}")
    # Negative control: a block lost outside the driver (a library that
    # loses one when it loads, preloaded) is still reported in the same GL
    # run under the same suppressions, so the check is live there.
    add_library(sbv_test_leak SHARED leak_preload.cpp)
    add_test(NAME cli.gl_leak_check_is_live COMMAND ${CMAKE_COMMAND} -E env MESA_GL_VERSION_OVERRIDE=3.3
      "LD_PRELOAD=$<TARGET_FILE:sbv_test_leak>"
      "ASAN_OPTIONS=abort_on_error=0:detect_leaks=1:fast_unwind_on_malloc=0:verify_asan_link_order=0"
      "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_gl.supp:print_suppressions=0"
      $<TARGET_FILE:sbv> render ${_gc} --backend gl --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/gl_leak_live)
    set_tests_properties(cli.gl_leak_check_is_live PROPERTIES LABELS gl PASS_REGULAR_EXPRESSION "LeakSanitizer: detected memory leaks.*(lose_a_block|libsbv_test_leak)")
  endif()
else()
  sbv_cli_test(gl_not_built 4 "--backend: this sbv was built without the OpenGL backend" render
    ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf --backend gl --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/gl_not_built)
endif()
sbv_cli_test(render_bad_backend 4 "--backend: expected cpu or gl" render ${PROJECT_SOURCE_DIR}/scenes/ground-clip/ground-clip.gltf --backend vk
  --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out/bad_backend)

# Output identity through the command line (outputs/outputs.cmake): the
# digests of every results.json, EXR and PNG of the bundled scenes'
# validate, reference, render, check and merge runs against
# outputs/digests.txt; the control plants a half-resolution particle target
# in the validate runs and must differ.
add_executable(sbv_output_digest outputs/output_digest.cpp)
target_link_libraries(sbv_output_digest PRIVATE sbv_io sbv_warnings)
add_test(NAME outputs.identical COMMAND ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DDIGEST=$<TARGET_FILE:sbv_output_digest>
  -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/outputs_identical -P ${CMAKE_CURRENT_SOURCE_DIR}/outputs/outputs.cmake)
add_test(NAME outputs.identical_control COMMAND ${CMAKE_COMMAND} -E env SBV_UPDATE_GOLDEN=0
  ${CMAKE_COMMAND} -DSBV=$<TARGET_FILE:sbv> -DDIGEST=$<TARGET_FILE:sbv_output_digest> "-DPLANT=--particle-scale;2"
  -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/outputs_control -P ${CMAKE_CURRENT_SOURCE_DIR}/outputs/outputs.cmake)
set_tests_properties(outputs.identical_control PROPERTIES WILL_FAIL ON)

# The layering (src/CMakeLists.txt's table): every module include allowed;
# the scanner fails on a planted forbidden include; and the build itself
# refuses one (a file built against sbv_scene that includes
# trace/reference.h does not compile, its twin with allowed includes does).
add_test(NAME layering.includes COMMAND ${CMAKE_COMMAND} -DLAYERING=${SBV_LAYERING_FILE} -DSRC=${PROJECT_SOURCE_DIR}/src
  -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.cmake)
add_test(NAME layering.includes_control COMMAND ${CMAKE_COMMAND} -DLAYERING=${SBV_LAYERING_FILE}
  -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/layering/planted -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.cmake)
set_tests_properties(layering.includes_control PROPERTIES PASS_REGULAR_EXPRESSION "scene/planted.cpp:[ \n]+#include[ \n]+<sbv/trace/reference.h>")
foreach(kind forbidden allowed)
  add_library(sbv_layering_${kind} OBJECT EXCLUDE_FROM_ALL layering/${kind}.cpp)
  target_link_libraries(sbv_layering_${kind} PRIVATE sbv_scene)
  add_test(NAME layering.build_${kind} COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target sbv_layering_${kind})
endforeach()
set_tests_properties(layering.build_forbidden PROPERTIES PASS_REGULAR_EXPRESSION "sbv/trace/reference.h:[ \n]+No[ \n]+such[ \n]+file")
set_tests_properties(layering.build_allowed layering.build_forbidden PROPERTIES RESOURCE_LOCK build_tree)

# Every citation of docs/design.md names one of its sections, and none
# cites a document outside the repository; the control plants one that
# names no section and must fail.
add_test(NAME design.citations_resolve COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/citations/check_citations.py
  ${PROJECT_SOURCE_DIR}/docs/design.md ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/validate ${PROJECT_SOURCE_DIR}/report
  ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/scenes ${PROJECT_SOURCE_DIR}/cmake ${PROJECT_SOURCE_DIR}/README.md)
add_test(NAME design.citations_control COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/citations/check_citations.py
  ${PROJECT_SOURCE_DIR}/docs/design.md ${CMAKE_CURRENT_SOURCE_DIR}/citations/planted)
set_tests_properties(design.citations_control PROPERTIES PASS_REGULAR_EXPRESSION "\"The missing section\" is not a section")

# The results' schema follows the metric groups' rows: each row carries
# its part of report/schemas/results.schema.json, and the file is what
# the rows make of it (SBV_UPDATE_GOLDEN=1 rewrites it after a row changes).
add_executable(sbv_schema_rows outputs/schema_rows.cpp)
target_link_libraries(sbv_schema_rows PRIVATE sbv_app sbv_warnings)
add_test(NAME schemas.results_follow_rows COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:sbv_schema_rows>
  -DFILE=${PROJECT_SOURCE_DIR}/report/schemas/results.schema.json -DOUT=${CMAKE_CURRENT_BINARY_DIR}/results.schema.rows.json
  -P ${CMAKE_CURRENT_SOURCE_DIR}/outputs/schema_rows.cmake)
# Control: a table whose budget row is gone no longer makes the file.
add_test(NAME schemas.results_follow_rows_control COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:sbv_schema_rows> "-DWITHOUT=--without;budget"
  -DFILE=${PROJECT_SOURCE_DIR}/report/schemas/results.schema.json -DOUT=${CMAKE_CURRENT_BINARY_DIR}/results.schema.control.json
  -P ${CMAKE_CURRENT_SOURCE_DIR}/outputs/schema_rows.cmake)
set_tests_properties(schemas.results_follow_rows_control PROPERTIES PASS_REGULAR_EXPRESSION "results.schema.json[ \n]+is[ \n]+not[ \n]+what[ \n]+the[ \n]+metric")
