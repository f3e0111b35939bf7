// Helpers shared by the tests.
#pragma once

#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>

#include <sbv/scene/scene.h>
#include <sbv/splat/method.h>
#include <sbv/util/image.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace sbv::test {

// Path of a file in the source tree.
inline std::string source_path(const std::string& rel) { return std::string(SBV_SOURCE_DIR) + "/" + rel; }

// This process's own scratch folder. ctest runs every test in a process of its
// own, several at once: a folder shared between processes lets one test read
// the file another has just written under the same name. The folder is
// removed when the process exits (SBV_KEEP_TEST_FILES=1 keeps it).
inline const std::string& scratch_dir() {
  struct Scratch {
    std::string path = ::testing::TempDir() + "sbv_tests_" + std::to_string(::getpid());
    Scratch() { make_dirs(path); }
    ~Scratch() {
      std::error_code ec;
      if (!std::getenv("SBV_KEEP_TEST_FILES")) std::filesystem::remove_all(path, ec);
    }
  };
  static const Scratch s;
  return s.path;
}

// The environment of an sbv process a test starts. Under ASan it checks
// memory errors but not leaks: GCC 12's LeakSanitizer crashes in its
// exit-time scan of sbv processes that loaded OpenImageIO's dependencies
// (tests/CMakeLists.txt says the same for the command-line tests).
inline void sbv_child_environment() {
#if defined(__SANITIZE_ADDRESS__)
  ::setenv("ASAN_OPTIONS", "abort_on_error=1:detect_leaks=0", 1);
#endif
}

// Runs the sbv binary with `args` (output discarded); returns its exit code.
// `stdout_to`: a file for its standard output (else it is discarded).
inline int run_sbv(const std::string& args, const std::string& stdout_to = "") {
#if defined(__SANITIZE_ADDRESS__)
  const std::string env = "ASAN_OPTIONS=abort_on_error=1:detect_leaks=0 ";
#else
  const std::string env;
#endif
  const std::string cmd = env + std::string(SBV_BINARY) + " " + args + " > " + (stdout_to.empty() ? "/dev/null" : stdout_to) + " 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A fresh, empty folder `name` in this process's scratch folder.
inline std::string temp_dir(const std::string& name) {
  const std::string dir = scratch_dir() + "/" + name;
  std::filesystem::remove_all(dir);
  make_dirs(dir);
  return dir;
}

// Writes `text` to a file in this process's scratch folder; returns its path.
inline std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = scratch_dir() + "/" + name;
  write_file_atomic(path, text);
  return path;
}

// Every glTF and GLB under scenes/ (real models and bundled scenes), sorted.
inline std::vector<std::string> every_model() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(source_path("scenes"))) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".gltf" || ext == ".glb")) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The scene's first perspective camera, or -1.
inline int perspective_camera(const Scene& s) {
  for (size_t i = 0; i < s.cameras.size(); ++i)
    if (s.cameras[i].type == CameraType::perspective) return int(i);
  return -1;
}

// Every row of the method table.
inline std::vector<SplatMethod> all_methods() {
  std::vector<SplatMethod> m;
  for (const SplatMethodInfo& i : splat_methods()) m.push_back(&i);
  return m;
}

// True if render() gives the same bits with 1 and with 2 worker threads.
inline bool same_bits_on_1_and_2_threads(const std::function<ChannelImage()>& render) {
  ChannelImage one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = render();
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = render();
  }
  return one.names == two.names && one.data.size() == two.data.size() &&
         std::memcmp(one.data.data(), two.data.data(), one.data.size() * sizeof(float)) == 0;
}

// Rewrites one glTF primitive of the SBV_particles extension into the
// deprecated extras form (docs/scenes.md, "Particle schema"): the extension's
// parameters become its extras, _SBV_X attributes and morph-target entries
// become _X. Returns false (and changes nothing) for any other primitive.
inline bool particles_to_extras_form(nlohmann::json& prim) {
  if (!prim.contains("extensions") || !prim["extensions"].contains("SBV_particles")) return false;
  auto rename = [](nlohmann::json& attrs) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = attrs.begin(); it != attrs.end(); ++it)
      out[it.key().rfind("_SBV_", 0) == 0 ? "_" + it.key().substr(5) : it.key()] = it.value();
    attrs = out;
  };
  prim["extras"] = prim["extensions"]["SBV_particles"];
  prim["extensions"].erase("SBV_particles");
  if (prim["extensions"].empty()) prim.erase("extensions");
  rename(prim["attributes"]);
  if (prim.contains("targets"))
    for (nlohmann::json& t : prim["targets"]) rename(t);
  return true;
}

}  // namespace sbv::test
