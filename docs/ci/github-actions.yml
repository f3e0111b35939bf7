# A GitHub Actions workflow that gates a renderer with sbv: it builds sbv
# on Debian 12, renders your frames (replace the render step), checks them
# against the exact reference, and shows the verdict in the run's summary
# and the gates as test results. sbv's exit code fails the job: 2 when a
# gate failed, 1 when one only warned (continue-on-error turns a warning
# into a yellow step if you prefer).
name: sbv accuracy gates
on: [push, pull_request]
jobs:
  sbv:
    runs-on: ubuntu-latest
    container: debian:12
    steps:
      - uses: actions/checkout@v4
      - name: Build sbv
        run: |
          apt-get update && apt-get install -y git
          git clone --depth 1 "$SBV_REPOSITORY" sbv
          cd sbv && sh cmake/install-deps.sh && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2
        env:
          SBV_REPOSITORY: https://example.invalid/sbv.git
      - name: Render with your renderer
        run: sbv/build/validate/sbv render sbv/scenes/ground-clip/ground-clip.gltf --size 128x128 --method spherical-exact --out frames
      - name: Check against the exact reference
        run: |
          sbv/build/validate/sbv check sbv/scenes/ground-clip/ground-clip.gltf --candidate frames/render.exr \
            --gate 'candidate:pixel.alpha.rmse<=0.02' --junit junit.xml --summary summary.md --out check
      - name: Summary
        if: always()
        run: cat summary.md >> "$GITHUB_STEP_SUMMARY"
      - name: Keep the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: sbv-report
          path: |
            check/
            junit.xml
