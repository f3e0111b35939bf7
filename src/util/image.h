// A float image with named channels: what renderers produce and what the
// EXR files sbv reads and writes hold.
#pragma once

#include <sbv/util/api.h>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// A float image with named channels, interleaved, row 0 on top.
struct ChannelImage {
  int width = 0;
  int height = 0;
  std::vector<std::string> names;
  std::vector<float> data;  // width * height * names.size()

  int channel(const std::string& name) const {  // index or -1
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return int(i);
    return -1;
  }
  float at(int x, int y, int c) const { return data[(size_t(y) * size_t(width) + size_t(x)) * names.size() + size_t(c)]; }
  float& at(int x, int y, int c) { return data[(size_t(y) * size_t(width) + size_t(x)) * names.size() + size_t(c)]; }
};

SBV_API_END
}  // namespace sbv
