// Helpers shared by the tests.
#pragma once

#include "util/atomic_file.h"
#include "util/error.h"

#include "splat/method.h"
#include "util/image.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <vector>
#include <functional>
#include <string>

namespace sbv::test {

// Path of a file in the source tree.
inline std::string source_path(const std::string& rel) { return std::string(SBV_SOURCE_DIR) + "/" + rel; }

// Writes `text` to a fresh file in the test temp folder; returns its path.
inline std::string write_temp(const std::string& name, const std::string& text) {
  const std::string dir = ::testing::TempDir() + "sbv_tests";
  make_dirs(dir);
  const std::string path = dir + "/" + name;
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

}  // namespace sbv::test
