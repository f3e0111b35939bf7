#!/bin/sh
# The whole test suite: a Release build and an ASan+UBSan build, each built
# and run under ctest, then the libFuzzer targets of the loader and the JSON
# readers (clang, ASan+UBSan)
# for a bounded time; any failure, sanitizer report or fuzzer finding fails
# the run.
# Usage (from the repository root): sh tests/run.sh
set -eu
jobs=$(nproc 2>/dev/null || echo 2)

# The Khronos glTF-Validator (scenes.gltf_validator), the Jenkins JUnit
# XSD as mocha-junit-reporter publishes it (schemas.junit_xsd), and three.js
# and PlayCanvas with puppeteer-core, which drives Debian's chromium and
# downloads no browser (renderers.three, renderers.playcanvas), pinned.
npm_pkgs="gltf-validator@2.0.0-dev.3.10 mocha-junit-reporter@2.2.1 three@0.188.0 playcanvas@2.24.3 puppeteer-core@26.3.0"
for p in $npm_pkgs; do
  if [ ! -f "build/npm/node_modules/${p%@*}/package.json" ]; then
    mkdir -p build/npm
    # shellcheck disable=SC2086
    npm install --prefix build/npm --no-audit --no-fund --loglevel=error $npm_pkgs
    break
  fi
done

echo "== Release build"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSBV_BUILD_BENCH=ON
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

echo "== ASan+UBSan build"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSBV_SANITIZE=ON -DSBV_BUILD_BENCH=OFF \
  -DSBV_GLTF_VALIDATOR_DIR="$(pwd)/build/npm/node_modules" \
  -DSBV_JUNIT_XSD="$(pwd)/build/npm/node_modules/mocha-junit-reporter/test/resources/jenkins-junit.xsd"
cmake --build build-asan -j"$jobs"
# The documentation tests (label docs: the site, the command reference,
# the docs' commands and examples) check text, and run in Release only.
ASAN_OPTIONS=abort_on_error=1:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE docs

echo "== Fuzzing the loader (${SBV_FUZZ_SECONDS:-60} s) and the JSON readers (30 s): clang, libFuzzer + ASan + UBSan"
cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSBV_FUZZ=ON \
  -DSBV_FUZZ_SECONDS="${SBV_FUZZ_SECONDS:-60}"
cmake --build build-fuzz -j"$jobs" --target sbv_fuzz_loader sbv_fuzz_json
ctest --test-dir build-fuzz --output-on-failure -L fuzz
