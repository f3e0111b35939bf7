# A GitLab CI job that gates a renderer with sbv: build sbv, render your
# frames (replace the render command), check them against the exact
# reference; the gates show as the merge request's test report and the
# verdict as a markdown artifact. Exit 2 (a failed gate) fails the job,
# exit 1 (a warning) is allowed to pass with a warning.
sbv-accuracy:
  image: debian:12
  variables:
    SBV_REPOSITORY: https://example.invalid/sbv.git
  script:
    - apt-get update && apt-get install -y git
    - git clone --depth 1 "$SBV_REPOSITORY" sbv
    - cd sbv && sh cmake/install-deps.sh && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2 && cd ..
    - sbv/build/validate/sbv render sbv/scenes/ground-clip/ground-clip.gltf --size 128x128 --method spherical-exact --out frames
    - sbv/build/validate/sbv check sbv/scenes/ground-clip/ground-clip.gltf --candidate frames/render.exr --gate 'candidate:pixel.alpha.rmse<=0.02' --junit junit.xml --summary summary.md --out check
  allow_failure:
    exit_codes: [1]
  artifacts:
    when: always
    paths: [check/, summary.md]
    reports:
      junit: junit.xml
