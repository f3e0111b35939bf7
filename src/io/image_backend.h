// The seam between sbv and OpenImageIO: a table of the image functions that
// need it, filled by the module libsbv_oiio.so (io/oiio_module.cpp) and
// loaded with dlopen on first use, so that commands which touch no image
// start without loading OpenImageIO's libraries. Internal to src/io.
#pragma once

#include <sbv/io/image_io.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace sbv {

constexpr int kImageBackendVersion = 3;  // bumped with any change to ImageBackend

struct ImageBackend {
  int version;
  void (*write_exr)(const std::string& path, const ChannelImage& img, const ExrProvenance* provenance);
  void (*write_exr_parts)(const std::string& path, const std::vector<std::pair<std::string, ChannelImage>>& parts);
  ChannelImage (*read_image)(const std::string& path);
  std::string (*image_attribute)(const std::string& path, const std::string& name);
  void (*write_png_rgb8)(const std::string& path, int width, int height, const std::vector<uint8_t>& px,
                         const std::string& description);  // atomic; description: ImageDescription, or empty
  // OpenImageIO's ImageBufAlgo::color_map `name` ("inferno", "magma",
  // "viridis") sampled at 256 levels: 256 RGB entries.
  std::vector<uint8_t> (*colour_map_lut)(const char* name);
  const char* (*library_version)();  // "OpenImageIO 2.4.7.1"
};

// The module's table, loaded once (thread-safe). Looked for, in order: the
// file named by $SBV_OIIO_MODULE; libsbv_oiio.so beside the executable;
// ../lib/sbv/libsbv_oiio.so from it (an install); the build tree's. Throws
// sbv::Error naming the paths tried if none loads.
const ImageBackend& image_backend();

}  // namespace sbv
