#include "scene/gltf_safety.h"

#include "util/error.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <set>

namespace sbv {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Extensions sbv can honour when a file requires them.
const std::set<std::string> kSupportedRequired = {"KHR_texture_transform", "KHR_lights_punctual"};
// Compression extensions, named as such when required.
const std::set<std::string> kCompression = {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"};

// Opens a regular file for reading without ever blocking (a FIFO or a
// device is refused, not waited on). Returns -1 with *why set.
int open_regular(const std::string& path, uint64_t max_bytes, uint64_t* size, std::string* why) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    *why = errno == ENOENT ? "no such file" : std::string("cannot open: ") + std::strerror(errno);
    return -1;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    *why = S_ISDIR(st.st_mode) ? "is a folder, not a file" : "is not a regular file (a FIFO, device or socket)";
    return -1;
  }
  if (uint64_t(st.st_size) > max_bytes) {
    ::close(fd);
    *why = "is larger than sbv's limit of " + std::to_string(max_bytes) + " bytes";
    return -1;
  }
  *size = uint64_t(st.st_size);
  return fd;
}

bool read_all(int fd, uint64_t size, std::vector<unsigned char>* out, std::string* why) {
  out->resize(size_t(size));
  size_t done = 0;
  while (done < out->size()) {
    const ssize_t n = ::read(fd, out->data() + done, out->size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *why = n < 0 ? std::string("read failed: ") + std::strerror(errno) : "file shrank while being read";
      return false;
    }
    done += size_t(n);
  }
  return true;
}

uint32_t le32(const unsigned char* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }

// Deepest nesting of objects and arrays in JSON text (strings skipped);
// stops counting once past `limit`, returning the byte where it was.
int nesting_depth(const unsigned char* s, size_t n, int limit, size_t* where) {
  int depth = 0, deepest = 0;
  bool in_string = false, escape = false;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = s[i];
    if (in_string) {
      if (escape) escape = false;
      else if (c == '\\') escape = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '{' || c == '[') {
      if (++depth > deepest) deepest = depth;
      if (depth > limit) {
        *where = i;
        return depth;
      }
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return deepest;
}

// Percent-decoding of a URI path (RFC 3986); invalid escapes stay as they are.
std::string uri_decode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    auto hex = [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) ? (std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : (std::tolower(c) - 'a' + 10)) : -1; };
    if (s[i] == '%' && i + 2 < s.size() && hex(s[i + 1]) >= 0 && hex(s[i + 2]) >= 0) {
      out += char(hex(s[i + 1]) * 16 + hex(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

struct Checker {
  const SceneFile& file;
  const LoadLimits& limits;
  const json& doc;

  [[noreturn]] void fail(const std::string& ptr, const std::string& what) const { throw Error({file.path, ptr}, what); }

  // The array at `key`, or an empty one; anything else is an error.
  const json& array(const char* key) const {
    static const json empty = json::array();
    if (!doc.contains(key)) return empty;
    const json& a = doc[key];
    if (!a.is_array()) fail(std::string("/") + key, "expected an array");
    return a;
  }

  // A non-negative integer property (integral floats accepted), or `def`.
  uint64_t uint(const json& obj, const char* key, const std::string& ptr, uint64_t def) const {
    if (!obj.is_object() || !obj.contains(key)) return def;
    const json& v = obj[key];
    if (v.is_number_unsigned()) return v.get<uint64_t>();
    if (v.is_number_integer()) {
      if (v.get<int64_t>() >= 0) return uint64_t(v.get<int64_t>());
    } else if (v.is_number_float()) {
      const double d = v.get<double>();
      if (d >= 0 && d <= 9007199254740992.0 && d == std::floor(d)) return uint64_t(d);
    }
    fail(ptr + "/" + key, "expected a non-negative integer, got " + v.dump());
  }

  bool has(const json& obj, const char* key) const { return obj.is_object() && obj.contains(key); }

  // A URI that is not a data: URI, resolved and checked; returns its size.
  uint64_t check_uri(const std::string& uri, const std::string& ptr) const {
    const std::string rel = uri_decode(uri);
    if (rel.empty()) fail(ptr, "expected a file name or a data: URI");
    if (rel.find('\0') != std::string::npos) fail(ptr, "contains a NUL character");
    const fs::path target = fs::path(rel).is_absolute() ? fs::path(rel) : fs::path(file.dir) / rel;
    std::error_code ec;
    if (fs::equivalent(target, fs::path(file.dir), ec)) fail(ptr, "'" + rel + "' names the scene's folder, not a file");
    if (!limits.allow_outside_uris && !inside_folder(target.string(), file.dir))
      fail(ptr, "refers to a file outside the scene's folder; only data: URIs and files below the folder load "
                "(pass --allow-outside-uris to permit it)");
    std::string why;
    uint64_t size = 0;
    const int fd = open_regular(target.string(), limits.max_file_bytes, &size, &why);
    if (fd < 0) fail(ptr, "'" + rel + "' " + why);
    ::close(fd);
    return size;
  }

  void extensions() const {
    const json& req = array("extensionsRequired");
    for (size_t i = 0; i < req.size(); ++i) {
      if (!req[i].is_string()) fail("/extensionsRequired/" + std::to_string(i), "expected a string");
      const std::string e = req[i].get<std::string>();
      if (kSupportedRequired.count(e)) continue;
      fail("/extensionsRequired/" + std::to_string(i),
           "required extension " + e + (kCompression.count(e) ? " (mesh compression)" : "") +
               " is not supported by sbv (supported: KHR_texture_transform, KHR_lights_punctual)");
    }
  }

  std::vector<uint64_t> buffers() const {
    const json& bufs = array("buffers");
    std::vector<uint64_t> len(bufs.size());
    for (size_t i = 0; i < bufs.size(); ++i) {
      const std::string ptr = "/buffers/" + std::to_string(i);
      const json& b = bufs[i];
      if (!b.is_object()) fail(ptr, "expected an object");
      if (!has(b, "byteLength")) fail(ptr + "/byteLength", "missing");
      len[i] = uint(b, "byteLength", ptr, 0);
      if (len[i] < 1) fail(ptr + "/byteLength", "expected byteLength >= 1");
      if (len[i] > limits.max_file_bytes) fail(ptr + "/byteLength", "exceeds sbv's limit of " + std::to_string(limits.max_file_bytes) + " bytes");
      if (!has(b, "uri")) {
        if (!(file.glb && i == 0)) fail(ptr, "has no uri (only the first buffer of a GLB may omit it)");
        if (len[i] > file.bin_size)
          fail(ptr + "/byteLength", "is " + std::to_string(len[i]) + " but the GLB's BIN chunk holds " + std::to_string(file.bin_size) + " bytes");
        continue;
      }
      if (!b["uri"].is_string()) fail(ptr + "/uri", "expected a string");
      const std::string uri = b["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      const uint64_t size = check_uri(uri, ptr + "/uri");
      if (size < len[i]) fail(ptr + "/byteLength", "is " + std::to_string(len[i]) + " but '" + uri_decode(uri) + "' holds " + std::to_string(size) + " bytes");
    }
    return len;
  }

  size_t buffer_views(const std::vector<uint64_t>& buffer_len) const {
    const json& views = array("bufferViews");
    for (size_t i = 0; i < views.size(); ++i) {
      const std::string ptr = "/bufferViews/" + std::to_string(i);
      const json& v = views[i];
      if (!v.is_object()) fail(ptr, "expected an object");
      if (!has(v, "buffer")) fail(ptr + "/buffer", "missing");
      const uint64_t b = uint(v, "buffer", ptr, 0);
      if (b >= buffer_len.size()) fail(ptr + "/buffer", "buffer " + std::to_string(b) + " does not exist (" + std::to_string(buffer_len.size()) + " buffers)");
      const uint64_t off = uint(v, "byteOffset", ptr, 0), len = uint(v, "byteLength", ptr, 0);
      if (off > buffer_len[b] || len > buffer_len[b] - off)
        fail(ptr + "/byteLength", "needs bytes [" + std::to_string(off) + ", " + std::to_string(off + len) + ") but buffer " +
                                      std::to_string(b) + " holds " + std::to_string(buffer_len[b]) + " bytes");
    }
    return views.size();
  }

  void images(size_t nviews) const {
    const json& imgs = array("images");
    for (size_t i = 0; i < imgs.size(); ++i) {
      const std::string ptr = "/images/" + std::to_string(i);
      const json& im = imgs[i];
      if (!im.is_object()) fail(ptr, "expected an object");
      if (has(im, "bufferView") && uint(im, "bufferView", ptr, 0) >= nviews)
        fail(ptr + "/bufferView", "bufferView " + im["bufferView"].dump() + " does not exist (" + std::to_string(nviews) + " buffer views)");
      if (has(im, "uri")) {
        if (!im["uri"].is_string()) fail(ptr + "/uri", "expected a string");
        const std::string uri = im["uri"].get<std::string>();
        if (uri.rfind("data:", 0) != 0) check_uri(uri, ptr + "/uri");
      }
    }
  }

  void accessors(size_t nviews) const {
    const json& accs = array("accessors");
    for (size_t i = 0; i < accs.size(); ++i) {
      const std::string ptr = "/accessors/" + std::to_string(i);
      const json& a = accs[i];
      if (!a.is_object()) fail(ptr, "expected an object");
      const uint64_t count = uint(a, "count", ptr, 0);
      if (count > limits.max_elements)
        fail(ptr + "/count", "count " + std::to_string(count) + " exceeds sbv's limit of " + std::to_string(limits.max_elements) + " elements");
      if (has(a, "bufferView") && uint(a, "bufferView", ptr, 0) >= nviews)
        fail(ptr + "/bufferView", "bufferView " + a["bufferView"].dump() + " does not exist (" + std::to_string(nviews) + " buffer views)");
      uint64_t sparse = 0;
      if (has(a, "sparse")) {
        const json& s = a["sparse"];
        sparse = uint(s, "count", ptr + "/sparse", 0);
        for (const char* part : {"indices", "values"})
          if (has(s, part) && uint(s[part], "bufferView", ptr + "/sparse/" + part, 0) >= nviews)
            fail(ptr + "/sparse/" + part + "/bufferView", "bufferView does not exist (" + std::to_string(nviews) + " buffer views)");
      }
      // Without a bufferView the elements are zeros the file does not
      // hold: a tiny file could ask for gigabytes.
      if (!has(a, "bufferView") && count > std::max<uint64_t>(limits.max_zero_filled, 16 * sparse))
        fail(ptr + "/count", "count " + std::to_string(count) + " without a bufferView exceeds sbv's limit of " +
                                 std::to_string(std::max<uint64_t>(limits.max_zero_filled, 16 * sparse)) +
                                 " zero-filled elements (1M, or 16 per sparse element)");
    }
  }

  void nodes() const {
    const json& n = array("nodes");
    if (n.size() > size_t(limits.max_nodes))
      fail("/nodes", std::to_string(n.size()) + " nodes exceed sbv's limit of " + std::to_string(limits.max_nodes));
  }
};

}  // namespace

bool inside_folder(const std::string& path, const std::string& dir) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) return false;
  const fs::path d = fs::weakly_canonical(fs::absolute(dir.empty() ? "." : dir, ec), ec);
  if (ec) return false;
  auto pi = p.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++pi) {
    if (di->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *di) return false;
  }
  return pi != p.end();  // strictly below the folder
}

bool read_scene_resource(const std::string& abs, const std::string& dir, bool allow_outside, uint64_t max_bytes,
                         std::vector<unsigned char>* out, std::string* why) {
  if (!allow_outside && !inside_folder(abs, dir)) {
    *why = "outside the scene's folder";
    return false;
  }
  uint64_t size = 0;
  const int fd = open_regular(abs, max_bytes, &size, why);
  if (fd < 0) return false;
  const bool ok = read_all(fd, size, out, why);
  ::close(fd);
  return ok;
}

SceneFile read_scene_file(const std::string& path, const LoadLimits& limits) {
  SceneFile f;
  f.path = path;
  f.dir = fs::path(path).parent_path().string();
  if (f.dir.empty()) f.dir = ".";
  std::string why;
  uint64_t size = 0;
  const int fd = open_regular(path, limits.max_file_bytes, &size, &why);
  if (fd < 0) throw Error({path, ""}, why);
  const bool ok = read_all(fd, size, &f.bytes, &why);
  ::close(fd);
  if (!ok) throw Error({path, ""}, why);
  return scene_file_from_bytes(path, f.dir, std::move(f.bytes));
}

SceneFile scene_file_from_bytes(const std::string& path, const std::string& dir, std::vector<unsigned char> bytes) {
  SceneFile f;
  f.path = path;
  f.dir = dir;
  f.bytes = std::move(bytes);
  const unsigned char* b = f.bytes.data();
  f.glb = f.bytes.size() >= 4 && std::memcmp(b, "glTF", 4) == 0;
  if (!f.glb) {
    f.json_offset = 0;
    f.json_size = f.bytes.size();
    return f;
  }
  // GLB: 12-byte header, then chunks of (length, type, data), 4-aligned.
  if (f.bytes.size() < 20) throw Error({path, ""}, "GLB shorter than its 20-byte header");
  if (le32(b + 4) != 2) throw Error({path, ""}, "GLB version " + std::to_string(le32(b + 4)) + ", expected 2");
  if (le32(b + 8) > f.bytes.size())
    throw Error({path, ""}, "GLB header says " + std::to_string(le32(b + 8)) + " bytes but the file holds " + std::to_string(f.bytes.size()));
  const size_t total = le32(b + 8);
  if (total < 20) throw Error({path, ""}, "GLB header says " + std::to_string(total) + " bytes, less than the header itself");
  const uint32_t jlen = le32(b + 12);
  if (le32(b + 16) != 0x4E4F534Au) throw Error({path, ""}, "GLB's first chunk is not JSON");
  if (uint64_t(jlen) > total - 20) throw Error({path, ""}, "GLB JSON chunk runs past the end of the file");
  f.json_offset = 20;
  f.json_size = jlen;
  const size_t next = 20 + ((size_t(jlen) + 3) & ~size_t(3));
  if (next + 8 <= total && le32(b + next + 4) == 0x004E4942u) {
    const uint32_t blen = le32(b + next);
    if (uint64_t(blen) > total - next - 8) throw Error({path, ""}, "GLB BIN chunk runs past the end of the file");
    f.bin_size = blen;
  }
  return f;
}

void preflight(const SceneFile& file, const LoadLimits& limits) {
  const unsigned char* text = file.bytes.data() + file.json_offset;
  size_t where = 0;
  if (nesting_depth(text, file.json_size, limits.max_json_depth, &where) > limits.max_json_depth)
    throw Error({file.path, ""}, "JSON nests deeper than sbv's limit of " + std::to_string(limits.max_json_depth) +
                                     " levels (at byte " + std::to_string(file.json_offset + where) + ")");
  const json doc = json::parse(text, text + file.json_size, nullptr, false);
  if (doc.is_discarded()) throw Error({file.path, ""}, "not a readable glTF 2.0 file: the JSON does not parse");
  if (!doc.is_object()) throw Error({file.path, ""}, "not a readable glTF 2.0 file: expected a JSON object at the top");
  const Checker c{file, limits, doc};
  c.extensions();
  const std::vector<uint64_t> buffer_len = c.buffers();
  const size_t nviews = c.buffer_views(buffer_len);
  c.images(nviews);
  c.accessors(nviews);
  c.nodes();
}

}  // namespace sbv
