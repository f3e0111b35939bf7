// Reading a scene file before the glTF parser sees it: regular files only,
// opened without blocking and bounded in size; JSON nesting bounded before
// any recursive parser runs; every buffer, buffer view, image and accessor
// range, every count and every URI checked against the file itself, each
// failure a located sbv::Error (file and JSON pointer). docs/bad-input.md.
#pragma once

#include <sbv/scene/gltf_load.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sbv {

// The scene file's bytes and, for a GLB, where its chunks are.
struct SceneFile {
  std::string path;        // as given
  std::string dir;         // the folder URIs resolve in
  std::vector<unsigned char> bytes;
  bool glb = false;
  size_t json_offset = 0, json_size = 0;  // the JSON text inside bytes
  size_t bin_size = 0;                    // GLB: the BIN chunk's length (0 if none)
};

// Reads `path` (a regular file of at most limits.max_file_bytes) and, for a
// GLB, checks its header and chunk lengths. Throws sbv::Error.
SceneFile read_scene_file(const std::string& path, const LoadLimits& limits);

// The same for bytes already in memory: `path` names them in messages,
// `dir` is where their URIs resolve.
SceneFile scene_file_from_bytes(const std::string& path, const std::string& dir, std::vector<unsigned char> bytes);

// Everything that must hold before tinygltf may parse the file: nesting
// depth, required extensions, buffer/bufferView/image/accessor ranges,
// counts, node count, and URIs (inside the scene's folder unless
// limits.allow_outside_uris; existing regular files; sizes). Throws.
void preflight(const SceneFile& file, const LoadLimits& limits);

// The one way sbv reads a file a scene refers to: `abs` must be a regular
// file (FIFOs and devices are refused without blocking), inside `dir`
// unless `allow_outside`, at most `max_bytes` long. On refusal returns false
// with a reason in *why that never reveals anything about a file outside
// the folder.
bool read_scene_resource(const std::string& abs, const std::string& dir, bool allow_outside, uint64_t max_bytes,
                         std::vector<unsigned char>* out, std::string* why);

// The glTF extensions sbv honours (KHR_texture_transform,
// KHR_lights_punctual, SBV_particles), in one list; a file may require
// only these.
const std::vector<std::string>& supported_extensions();
bool extension_supported(const std::string& name);

// The bytes of a data: URI ("data:MEDIATYPE;base64,..."); false with *why
// for anything else.
bool data_uri_bytes(const std::string& uri, std::vector<unsigned char>* out, std::string* why);

// Percent-decoding of a URI path (RFC 3986); invalid escapes stay as they are.
std::string uri_decode(const std::string& s);

// True if `path` names something inside folder `dir` (after resolving
// `..`, symbolic links and absolute paths).
bool inside_folder(const std::string& path, const std::string& dir);

}  // namespace sbv
