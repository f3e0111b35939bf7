#include <sbv/io/image_io.h>

#include <sbv/util/code_dir.h>

#include <sbv/util/atomic_file.h>

#include <sbv/io/image_backend.h>
#include <sbv/util/error.h>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace sbv {

namespace {

struct LoadedBackend {
  const ImageBackend* backend;
  std::string path;
};

LoadedBackend load_backend() {
  std::string errors;  // one line per path tried
  auto attempt = [&](const std::string& path) -> const ImageBackend* {
    void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* e = dlerror();
      errors += std::string("\n  ") + (e ? e : path);
      return nullptr;
    }
    using Entry = const ImageBackend* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(h, "sbv_image_backend"));
    const ImageBackend* b = entry ? entry() : nullptr;
    if (!b || b->version != kImageBackendVersion) {
      errors += "\n  " + path + ": not an sbv image module of version " + std::to_string(kImageBackendVersion);
      return nullptr;
    }
    return b;  // never closed: the process keeps it
  };
  std::vector<std::string> paths;
  if (const char* env = std::getenv("SBV_OIIO_MODULE")) paths.push_back(env);
  // Installed: bin/sbv finds LIBDIR/sbv/ (SBV_MODULE_FROM_BIN is the path
  // between them), LIBDIR/libsbv.so its own sbv/ folder; in the build
  // tree, the module where CMake built it.
  const std::string exe = executable_dir(), code = code_dir();
  paths.push_back(exe + "/libsbv_oiio.so");
  paths.push_back(exe + "/" SBV_MODULE_FROM_BIN "/libsbv_oiio.so");
  if (code != exe) paths.push_back(code + "/sbv/libsbv_oiio.so");
  paths.push_back(SBV_OIIO_MODULE_BUILD_PATH);
  for (const std::string& p : paths)
    if (const ImageBackend* b = attempt(p)) return {b, p};
  throw Error({"libsbv_oiio.so", ""}, "cannot load sbv's image module (OpenImageIO); tried:" + errors);
}

const LoadedBackend& loaded_backend() {
  static const LoadedBackend b = load_backend();
  return b;
}

}  // namespace

const ImageBackend& image_backend() { return *loaded_backend().backend; }

const std::string& image_module_path() { return loaded_backend().path; }

std::string image_library_version() { return image_backend().library_version(); }

void write_exr(const std::string& path, const ChannelImage& img, const ExrProvenance* provenance) {
  image_backend().write_exr(path, img, provenance);
}

void write_exr_parts(const std::string& path, const std::vector<std::pair<std::string, ChannelImage>>& parts) {
  image_backend().write_exr_parts(path, parts);
}

// Images sbv reads (candidates, cache entries) are regular files of at
// most 4 GiB: a FIFO or device is refused before a decoder opens it.
constexpr uint64_t kMaxImageFileBytes = uint64_t(4) << 30;

ChannelImage read_image(const std::string& path) {
  check_input_file(path, kMaxImageFileBytes);
  return image_backend().read_image(path);
}

std::string image_attribute(const std::string& path, const std::string& name) {
  check_input_file(path, kMaxImageFileBytes);
  return image_backend().image_attribute(path, name);
}

float linear_to_srgb(float c) {
  if (!(c > 0.0f)) return 0.0f;
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

void write_png_srgb(const std::string& path, int width, int height, const std::vector<float>& rgb) {
  std::vector<uint8_t> px(size_t(width) * size_t(height) * 3);
  for (size_t i = 0; i < px.size(); ++i) {
    const float e = std::clamp(linear_to_srgb(rgb[i]), 0.0f, 1.0f);
    px[i] = uint8_t(std::lround(e * 255.0f));
  }
  image_backend().write_png_rgb8(path, width, height, px, "");
}

}  // namespace sbv
