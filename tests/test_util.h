// Helpers shared by the tests.
#pragma once

#include "util/atomic_file.h"
#include "util/error.h"

#include <gtest/gtest.h>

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

}  // namespace sbv::test
