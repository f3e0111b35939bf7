// libFuzzer entry point for the glTF loader. Every input must end in a
// scene or an sbv::Error naming the file; anything else (a crash, a
// sanitizer report, another exception, a hang) is a finding. Scenes that
// load are also summarised and rendered at 4x4 by the reference and the
// splatting renderer, so that what the loader accepts is safe to use.
//   build:  cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DSBV_FUZZ=ON
//           cmake --build build-fuzz --target sbv_fuzz_loader
//   run:    build-fuzz/tests/fuzz/sbv_fuzz_loader CORPUS scenes tests/data/hostile
#include <sbv/scene/gltf_load.h>
#include <sbv/scene/scene_info.h>
#include <sbv/splat/splat.h>
#include <sbv/trace/reference.h>
#include <sbv/util/error.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Limits smaller than the defaults keep each run fast; the checks are the
  // same code.
  sbv::LoadLimits limits;
  limits.max_elements = size_t(1) << 16;
  limits.max_zero_filled = size_t(1) << 12;
  limits.max_nodes = 1 << 12;
  const std::vector<unsigned char> bytes(data, data + size);
  try {
    const sbv::Scene s = sbv::load_gltf_memory("fuzz.gltf", "/nonexistent-fuzz-dir", bytes, limits);
    (void)sbv::scene_info(s);
    if (s.cameras[0].type == sbv::CameraType::perspective) {
      sbv::ReferenceOptions ro;
      ro.blend = false;
      (void)sbv::render_reference(s, 0, 0.0, 4, 4, ro, nullptr);
      (void)sbv::render_splat(s, 0, 0.0, 4, 4, sbv::SplatOptions{}, nullptr);
    }
  } catch (const sbv::Error& e) {
    if (e.where().file != "fuzz.gltf") {
      std::fprintf(stderr, "error without the file's name: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not an sbv::Error: %s\n", e.what());
    std::abort();
  }
  return 0;
}
