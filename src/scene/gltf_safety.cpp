#include <sbv/scene/gltf_safety.h>

#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/util/json_read.h>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>

namespace sbv {

namespace fs = std::filesystem;
using nlohmann::json;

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

namespace {

// Compression extensions, named as such when required.
const std::set<std::string> kCompression = {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"};

// A non-negative integer of at most `max` (integral floats accepted, as some
// JSON writers emit them, up to 2^53); false for anything else.
bool as_integer(const json& v, uint64_t max, uint64_t* out) {
  if (v.is_number_unsigned()) {
    *out = v.get<uint64_t>();
  } else if (v.is_number_integer()) {
    if (v.get<int64_t>() < 0) return false;
    *out = uint64_t(v.get<int64_t>());
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!(d >= 0 && d <= 9007199254740992.0 && d == std::floor(d))) return false;
    *out = uint64_t(d);
  } else {
    return false;
  }
  return *out <= max;
}

// A URI as messages show it: at most 80 characters, control characters
// escaped (a data: URI may be megabytes long).
std::string shown_uri(const std::string& uri) {
  return printable(uri.size() > 80 ? uri.substr(0, 77) + "..." : uri);
}

// The decoded bytes of a data: URI ("data:[MEDIATYPE];base64,PAYLOAD", the
// only form glTF uses), or "" and *why. Only the first `want` bytes are
// decoded (an image's header); *size is the whole decoded length.
bool decode_data_uri(const std::string& uri, size_t want, std::vector<unsigned char>* out, uint64_t* size, std::string* why) {
  const size_t comma = uri.find(',');
  if (comma == std::string::npos) return *why = "a data: URI without the ',' before its data", false;
  const std::string head = uri.substr(5, comma - 5);
  if (head.size() < 7 || head.compare(head.size() - 7, 7, ";base64") != 0)
    return *why = "a data: URI that is not base64 (expected data:MEDIATYPE;base64,...)", false;
  const size_t n = uri.size() - comma - 1;
  if (n % 4 != 0) return *why = "its base64 data holds " + std::to_string(n) + " characters, not a multiple of 4", false;
  auto value = [](unsigned char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  size_t pad = 0;
  for (size_t i = comma + 1; i < uri.size(); ++i) {
    const unsigned char c = uri[i];
    if (c == '=' && i + 2 >= uri.size()) {
      ++pad;
      continue;
    }
    if (value(c) < 0 || pad)
      return *why = "its base64 data has the character " + printable(std::string(1, char(c))) + " at offset " + std::to_string(i - comma - 1), false;
  }
  *size = uint64_t(n / 4 * 3 - pad);
  out->clear();
  for (size_t i = comma + 1; i + 3 < uri.size() && out->size() < want; i += 4) {
    int v[4];
    for (int k = 0; k < 4; ++k) v[k] = uri[i + size_t(k)] == '=' ? 0 : value((unsigned char)uri[i + size_t(k)]);
    const uint32_t w = uint32_t(v[0]) << 18 | uint32_t(v[1]) << 12 | uint32_t(v[2]) << 6 | uint32_t(v[3]);
    out->push_back((unsigned char)(w >> 16));
    out->push_back((unsigned char)(w >> 8));
    out->push_back((unsigned char)w);
  }
  if (out->size() > *size) out->resize(size_t(*size));
  return true;
}

// Width, height and bytes per pixel once decoded (as tinygltf's decoder
// gives them: 4 channels, 8 or 16 bits) from a PNG's or JPEG's header;
// false where the bytes are neither (the decoder then says what it can).
bool image_header_size(const std::vector<unsigned char>& b, uint64_t* w, uint64_t* h, uint64_t* bytes_per_pixel) {
  auto be32 = [&](size_t i) { return uint32_t(b[i]) << 24 | uint32_t(b[i + 1]) << 16 | uint32_t(b[i + 2]) << 8 | uint32_t(b[i + 3]); };
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
  if (b.size() >= 26 && std::equal(kPng, kPng + 8, b.begin()) && std::equal(b.begin() + 12, b.begin() + 16, "IHDR")) {
    *w = be32(16);
    *h = be32(20);
    *bytes_per_pixel = b[24] == 16 ? 8 : 4;
    return true;
  }
  if (b.size() >= 4 && b[0] == 0xff && b[1] == 0xd8) {
    for (size_t i = 2; i + 9 < b.size();) {
      if (b[i] != 0xff) return false;
      const unsigned char m = b[i + 1];
      if (m == 0xff) {
        ++i;
        continue;
      }
      const size_t len = size_t(b[i + 2]) << 8 | b[i + 3];
      if (m >= 0xc0 && m <= 0xcf && m != 0xc4 && m != 0xc8 && m != 0xcc) {
        *h = uint64_t(b[i + 5]) << 8 | b[i + 6];
        *w = uint64_t(b[i + 7]) << 8 | b[i + 8];
        *bytes_per_pixel = 4;
        return true;
      }
      i += 2 + len;
    }
  }
  return false;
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
    uint64_t x = 0;
    if (as_integer(v, UINT64_MAX, &x)) return x;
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
      if (extension_supported(e)) continue;
      std::string supported;
      for (const std::string& name : supported_extensions()) supported += (supported.empty() ? "" : ", ") + name;
      fail("/extensionsRequired/" + std::to_string(i), "required extension " + e + (kCompression.count(e) ? " (mesh compression)" : "") +
                                                           " is not supported by sbv (supported: " + supported + ")");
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
      if (uri.rfind("data:", 0) == 0) {
        std::vector<unsigned char> head;
        uint64_t size = 0;
        std::string why;
        if (!decode_data_uri(uri, 0, &head, &size, &why)) fail(ptr + "/uri", why + " (\"" + shown_uri(uri) + "\")");
        if (size < len[i]) fail(ptr + "/byteLength", "is " + std::to_string(len[i]) + " but its data: URI holds " + std::to_string(size) + " bytes");
        continue;
      }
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
        // The header's size, before anything is decoded.
        std::vector<unsigned char> head;
        if (uri.rfind("data:", 0) != 0) {
          check_uri(uri, ptr + "/uri");
          const std::string rel = uri_decode(uri);
          const fs::path target = fs::path(rel).is_absolute() ? fs::path(rel) : fs::path(file.dir) / rel;
          std::string why;
          uint64_t size = 0;
          const int fd = open_regular(target.string(), limits.max_file_bytes, &size, &why);
          if (fd >= 0) {
            head.resize(size_t(std::min<uint64_t>(size, 1 << 16)));
            const ssize_t got = ::read(fd, head.data(), head.size());
            head.resize(got > 0 ? size_t(got) : 0);
            ::close(fd);
          }
        } else {
          uint64_t size = 0;
          std::string why;
          if (!decode_data_uri(uri, 1 << 16, &head, &size, &why)) fail(ptr + "/uri", why + " (\"" + shown_uri(uri) + "\")");
        }
        uint64_t w = 0, h = 0, bpp = 0;
        if (image_header_size(head, &w, &h, &bpp)) {
          if (w == 0 || h == 0) fail(ptr, "its header says " + std::to_string(w) + "x" + std::to_string(h) + " pixels");
          if (w > 65536 || h > 65536 || w * h * bpp > limits.max_image_bytes)
            fail(ptr, "its header says " + std::to_string(w) + "x" + std::to_string(h) + " pixels, " +
                          std::to_string((w * h * bpp) >> 20) + " MiB decoded, more than sbv's limit of " +
                          std::to_string(limits.max_image_bytes >> 20) + " MiB for one image");
        }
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

  // ---- the shape of every property sbv or tinygltf reads --------------
  // tinygltf reports a wrong type without saying where; these checks name
  // the JSON pointer first. One row per property: its name, what it must
  // be, whether it is required, and for number arrays their length.
  enum class Kind { index, size, number, string, boolean, object, objects, indices, numbers };  // index < 2^31, size < 2^53
  struct Prop {
    const char* name;
    Kind kind;
    bool required = false;
    size_t length = 0;  // numbers: exact length (0: any)
  };

  static bool is_index(const json& v) {
    uint64_t x = 0;
    return as_integer(v, (uint64_t(1) << 31) - 1, &x);
  }

  // Whether `v` is a value of a scalar kind (for arrays: of their
  // elements), and how to say what was expected.
  static bool matches(const json& v, Kind k) {
    switch (k) {
      case Kind::index:
      case Kind::indices: return is_index(v);
      case Kind::number:
      case Kind::numbers: return v.is_number();
      case Kind::string: return v.is_string();
      case Kind::boolean: return v.is_boolean();
      case Kind::object:
      case Kind::objects: return v.is_object();
      case Kind::size: return true;  // checked by uint(), with its own message
    }
    return false;
  }
  static const char* expected(Kind k) {
    switch (k) {
      case Kind::index:
      case Kind::indices:
      case Kind::size: return "a non-negative integer";
      case Kind::number:
      case Kind::numbers: return "a number";
      case Kind::string: return "a string";
      case Kind::boolean: return "true or false";
      case Kind::object:
      case Kind::objects: return "an object";
    }
    return "?";
  }
  static std::string brief(const json& v) { return v.dump().substr(0, 40); }

  void props(const json& obj, const std::string& ptr, std::initializer_list<Prop> list) const {
    if (!obj.is_object()) fail(ptr, "expected an object, got " + brief(obj));
    for (const Prop& p : list) {
      const std::string at = ptr + "/" + p.name;
      if (!obj.contains(p.name)) {
        if (p.required) fail(at, "missing (required)");
        continue;
      }
      const json& v = obj[p.name];
      if (p.kind == Kind::size) {
        (void)uint(obj, p.name, ptr, 0);  // non-negative integer below 2^53
      } else if (p.kind == Kind::objects || p.kind == Kind::indices || p.kind == Kind::numbers) {
        if (!v.is_array()) fail(at, "expected an array, got " + brief(v));
        if (p.length && v.size() != p.length) fail(at, "expected " + std::to_string(p.length) + " numbers, got " + std::to_string(v.size()));
        for (size_t i = 0; i < v.size(); ++i)
          if (!matches(v[i], p.kind)) fail(at + "/" + std::to_string(i), std::string("expected ") + expected(p.kind) + ", got " + brief(v[i]));
      } else if (!matches(v, p.kind)) {
        fail(at, std::string("expected ") + expected(p.kind) + ", got " + brief(v));
      }
    }
  }

  // Calls f(element, pointer) for every element of the top-level array `key`.
  template <class F>
  void each(const char* key, F f) const {
    const json& a = array(key);
    for (size_t i = 0; i < a.size(); ++i) f(a[i], std::string("/") + key + "/" + std::to_string(i));
  }

  // Every object's fields have the type the glTF 2.0 schema gives them,
  // array by array (the loader reads them after this).
  void shapes() const {
    props(doc, "", {{"asset", Kind::object, true}, {"scene", Kind::index}});
    props(doc["asset"], "/asset", {{"version", Kind::string, true}});
    accessor_shapes();
    animation_shapes();
    buffer_view_camera_image_shapes();
    material_shapes();
    mesh_shapes();
    node_sampler_scene_skin_texture_shapes();
    light_shapes();
  }

  // Accessors: component type, type, sparse storage.
  void accessor_shapes() const {
    each("accessors", [&](const json& a, const std::string& p) {
      props(a, p, {{"bufferView", Kind::index}, {"byteOffset", Kind::size}, {"componentType", Kind::index, true},
                   {"normalized", Kind::boolean}, {"count", Kind::size, true}, {"type", Kind::string, true},
                   {"max", Kind::numbers}, {"min", Kind::numbers}, {"sparse", Kind::object}});
      static const std::set<uint64_t> ctypes = {5120, 5121, 5122, 5123, 5125, 5126};
      if (!ctypes.count(a["componentType"].get<uint64_t>()))
        fail(p + "/componentType", "expected 5120, 5121, 5122, 5123, 5125 or 5126, got " + a["componentType"].dump());
      static const std::set<std::string> types = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
      if (!types.count(a["type"].get<std::string>())) fail(p + "/type", "expected SCALAR, VEC2..4 or MAT2..4, got " + a["type"].dump());
      if (a.contains("sparse")) {
        props(a["sparse"], p + "/sparse", {{"count", Kind::size, true}, {"indices", Kind::object, true}, {"values", Kind::object, true}});
        props(a["sparse"]["indices"], p + "/sparse/indices", {{"bufferView", Kind::index, true}, {"byteOffset", Kind::size}, {"componentType", Kind::index, true}});
        props(a["sparse"]["values"], p + "/sparse/values", {{"bufferView", Kind::index, true}, {"byteOffset", Kind::size}});
      }
    });
  }

  // Animations: channels and samplers.
  void animation_shapes() const {
    each("animations", [&](const json& a, const std::string& p) {
      props(a, p, {{"channels", Kind::objects, true}, {"samplers", Kind::objects, true}, {"name", Kind::string}});
      for (size_t i = 0; i < a["channels"].size(); ++i) {
        const std::string cp = p + "/channels/" + std::to_string(i);
        props(a["channels"][i], cp, {{"sampler", Kind::index, true}, {"target", Kind::object, true}});
        props(a["channels"][i]["target"], cp + "/target", {{"node", Kind::index}, {"path", Kind::string, true}});
      }
      for (size_t i = 0; i < a["samplers"].size(); ++i)
        props(a["samplers"][i], p + "/samplers/" + std::to_string(i),
              {{"input", Kind::index, true}, {"output", Kind::index, true}, {"interpolation", Kind::string}});
    });
  }

  // Buffer views, cameras (by type) and images.
  void buffer_view_camera_image_shapes() const {
    each("bufferViews", [&](const json& v, const std::string& p) {
      props(v, p, {{"buffer", Kind::index, true}, {"byteOffset", Kind::size}, {"byteLength", Kind::size, true},
                   {"byteStride", Kind::size}, {"target", Kind::index}});
    });
    each("cameras", [&](const json& c, const std::string& p) {
      props(c, p, {{"type", Kind::string, true}, {"perspective", Kind::object}, {"orthographic", Kind::object}, {"name", Kind::string}});
      const std::string type = c["type"].get<std::string>();
      if (type != "perspective" && type != "orthographic")
        fail(p + "/type", "expected \"perspective\" or \"orthographic\", got " + brief(c["type"]));
      if (!c.contains(type)) fail(p + "/" + type, "missing (required by type \"" + type + "\")");
      if (c.contains("perspective"))
        props(c["perspective"], p + "/perspective",
              {{"yfov", Kind::number, true}, {"znear", Kind::number, true}, {"zfar", Kind::number}, {"aspectRatio", Kind::number}});
      if (c.contains("orthographic"))
        props(c["orthographic"], p + "/orthographic",
              {{"xmag", Kind::number, true}, {"ymag", Kind::number, true}, {"zfar", Kind::number, true}, {"znear", Kind::number, true}});
    });
    each("images", [&](const json& im, const std::string& p) {
      props(im, p, {{"uri", Kind::string}, {"mimeType", Kind::string}, {"bufferView", Kind::index}, {"name", Kind::string}});
    });
  }

  // Materials and their texture references.
  void material_shapes() const {
    auto texture_ref = [&](const json& m, const std::string& p, const char* key) {
      if (m.contains(key)) props(m[key], p + "/" + key, {{"index", Kind::index, true}, {"texCoord", Kind::index}});
    };
    each("materials", [&](const json& m, const std::string& p) {
      props(m, p, {{"name", Kind::string}, {"pbrMetallicRoughness", Kind::object}, {"normalTexture", Kind::object},
                   {"occlusionTexture", Kind::object}, {"emissiveTexture", Kind::object}, {"emissiveFactor", Kind::numbers, false, 3},
                   {"alphaMode", Kind::string}, {"alphaCutoff", Kind::number}, {"doubleSided", Kind::boolean}});
      for (const char* t : {"normalTexture", "occlusionTexture", "emissiveTexture"}) texture_ref(m, p, t);
      if (m.contains("pbrMetallicRoughness")) {
        const std::string pp = p + "/pbrMetallicRoughness";
        props(m["pbrMetallicRoughness"], pp,
              {{"baseColorFactor", Kind::numbers, false, 4}, {"baseColorTexture", Kind::object}, {"metallicFactor", Kind::number},
               {"roughnessFactor", Kind::number}, {"metallicRoughnessTexture", Kind::object}});
        texture_ref(m["pbrMetallicRoughness"], pp, "baseColorTexture");
        texture_ref(m["pbrMetallicRoughness"], pp, "metallicRoughnessTexture");
      }
    });
  }

  // Meshes: at least one primitive, attributes naming accessors.
  void mesh_shapes() const {
    each("meshes", [&](const json& m, const std::string& p) {
      props(m, p, {{"primitives", Kind::objects, true}, {"weights", Kind::numbers}, {"name", Kind::string}});
      if (m["primitives"].empty()) fail(p + "/primitives", "expected at least one primitive");
      for (size_t i = 0; i < m["primitives"].size(); ++i) {
        const std::string pp = p + "/primitives/" + std::to_string(i);
        const json& prim = m["primitives"][i];
        props(prim, pp, {{"attributes", Kind::object, true}, {"indices", Kind::index}, {"material", Kind::index},
                         {"mode", Kind::index}, {"targets", Kind::objects}});
        for (const auto& [name, v] : prim["attributes"].items())
          if (!is_index(v)) fail(pp + "/attributes/" + name, "expected an accessor index, got " + brief(v));
      }
    });
  }

  // Nodes, samplers, scenes, skins and textures.
  void node_sampler_scene_skin_texture_shapes() const {
    each("nodes", [&](const json& n, const std::string& p) {
      props(n, p, {{"camera", Kind::index}, {"children", Kind::indices}, {"skin", Kind::index}, {"matrix", Kind::numbers, false, 16},
                   {"mesh", Kind::index}, {"rotation", Kind::numbers, false, 4}, {"scale", Kind::numbers, false, 3},
                   {"translation", Kind::numbers, false, 3}, {"weights", Kind::numbers}, {"name", Kind::string}});
    });
    each("samplers", [&](const json& s, const std::string& p) {
      props(s, p, {{"magFilter", Kind::index}, {"minFilter", Kind::index}, {"wrapS", Kind::index}, {"wrapT", Kind::index}});
    });
    each("scenes", [&](const json& s, const std::string& p) { props(s, p, {{"nodes", Kind::indices}, {"name", Kind::string}}); });
    each("skins", [&](const json& s, const std::string& p) {
      props(s, p, {{"inverseBindMatrices", Kind::index}, {"skeleton", Kind::index}, {"joints", Kind::indices, true}});
    });
    each("textures", [&](const json& t, const std::string& p) { props(t, p, {{"sampler", Kind::index}, {"source", Kind::index}}); });
  }

  // KHR_lights_punctual lights.
  void light_shapes() const {
    if (doc.contains("extensions") && doc["extensions"].is_object() && doc["extensions"].contains("KHR_lights_punctual")) {
      const std::string lp = "/extensions/KHR_lights_punctual";
      props(doc["extensions"]["KHR_lights_punctual"], lp, {{"lights", Kind::objects, true}});
      const json& lights = doc["extensions"]["KHR_lights_punctual"]["lights"];
      for (size_t i = 0; i < lights.size(); ++i)
        props(lights[i], lp + "/lights/" + std::to_string(i),
              {{"type", Kind::string, true}, {"color", Kind::numbers, false, 3}, {"intensity", Kind::number},
               {"range", Kind::number}, {"spot", Kind::object}, {"name", Kind::string}});
    }
  }

  void nodes() const {
    const json& n = array("nodes");
    if (n.size() > size_t(limits.max_nodes))
      fail("/nodes", std::to_string(n.size()) + " nodes exceed sbv's limit of " + std::to_string(limits.max_nodes));
    // Instances: one per primitive of each node's mesh (shapes() has
    // checked the types).
    const json& meshes = array("meshes");
    uint64_t instances = 0;
    for (const json& node : n)
      if (node.contains("mesh") && node["mesh"].get<uint64_t>() < meshes.size())
        instances += meshes[node["mesh"].get<size_t>()]["primitives"].size();
    if (instances > limits.max_instances)
      fail("/nodes", std::to_string(instances) + " mesh instances (primitives placed by nodes) exceed sbv's limit of " +
                         std::to_string(limits.max_instances));
  }
};

}  // namespace

bool data_uri_bytes(const std::string& uri, std::vector<unsigned char>* out, std::string* why) {
  uint64_t size = 0;
  return decode_data_uri(uri, std::numeric_limits<size_t>::max(), out, &size, why);
}

const std::vector<std::string>& supported_extensions() {
  static const std::vector<std::string> kSupported = {"KHR_texture_transform", "KHR_lights_punctual", "SBV_particles"};
  return kSupported;
}

bool extension_supported(const std::string& name) {
  const std::vector<std::string>& s = supported_extensions();
  return std::find(s.begin(), s.end(), name) != s.end();
}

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
  // The one JSON reader (util/json_read.h): syntax errors by line and
  // column, keys given twice and numbers beyond a double refused, located.
  JsonLimits jl;
  jl.max_depth = limits.max_json_depth + 1;  // nesting_depth above has the last word, with its byte offset
  jl.max_bytes = file.json_size;
  json doc;
  try {
    doc = parse_json(reinterpret_cast<const char*>(text), file.json_size, file.path, jl);
  } catch (const Error& e) {
    throw Error(e.where(), "not a readable glTF 2.0 file: " + e.detail());
  }
  if (!doc.is_object()) throw Error({file.path, ""}, "not a readable glTF 2.0 file: expected a JSON object at the top");
  const Checker c{file, limits, doc};
  c.shapes();
  c.extensions();
  const std::vector<uint64_t> buffer_len = c.buffers();
  const size_t nviews = c.buffer_views(buffer_len);
  c.images(nviews);
  c.accessors(nviews);
  c.nodes();
}

}  // namespace sbv
