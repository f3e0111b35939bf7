// Image files: float EXR with named channels (the contract between sbv
// and other renderers) and sRGB PNG previews. OpenImageIO stays in the
// module libsbv_oiio.so (io/oiio_module.cpp), loaded on first use.
#pragma once

#include <sbv/util/api.h>

#include <sbv/util/image.h>

#include <string>
#include <utility>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// Where an image came from, written into its EXR header: the standard
// worldToCamera and worldToNDC matrices (row-major, row vectors: p' = p M,
// as OpenEXR stores them) and sbv's own attributes sbv:scene, sbv:camera,
// sbv:time, sbv:version, sbv:options.
struct ExrProvenance {
  double world_to_camera[16] = {};
  double world_to_ndc[16] = {};
  std::string scene, camera, version, options;
  std::string build;       // sbv_build_id()
  std::string scene_hash;  // the content hash of the scene and the files it names
  std::string cache_key;   // a reference-cache entry's key (its hash), or empty
  double time = 0.0;
};

// Writes a float EXR (zip compression, deterministic), atomically.
void write_exr(const std::string& path, const ChannelImage& img, const ExrProvenance* provenance = nullptr);

// Writes a multi-part EXR, one part per (name, image), as compositors and
// Blender write them; atomically.
void write_exr_parts(const std::string& path, const std::vector<std::pair<std::string, ChannelImage>>& parts);

// Reads any image OpenImageIO can read as float channels with their names;
// the channels of a named part (multi-part EXR) are PART.CHANNEL. Throws
// sbv::Error naming the file.
ChannelImage read_image(const std::string& path);

// The value of header attribute `name` as text ("" if absent): strings
// quoted, matrices as 16 comma-separated numbers.
std::string image_attribute(const std::string& path, const std::string& name);

// Writes an 8-bit sRGB PNG from linear RGB (3 floats per pixel), atomically.
// Values are clamped to [0, 1] after encoding.
void write_png_srgb(const std::string& path, int width, int height, const std::vector<float>& rgb);

// The image module's file, loading it if no image was read or written yet
// (throws sbv::Error listing the paths tried where none loads).
const std::string& image_module_path();
// The image library the module was built with ("OpenImageIO 2.4.7");
// loads the module.
std::string image_library_version();

// sRGB transfer function (IEC 61966-2-1), linear -> encoded.
float linear_to_srgb(float c);

SBV_API_END
}  // namespace sbv
