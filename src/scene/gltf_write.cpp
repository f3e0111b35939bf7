#include <sbv/scene/gltf_write.h>

#include <sbv/scene/gltf_safety.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/base64.h>
#include <sbv/util/error.h>

// glm::rotation (GLM's experimental extensions: enabled for this file
// only, never in a header sbv installs).
#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtx/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace sbv {

using json = nlohmann::json;

GltfBuilder::GltfBuilder(json base) : doc(std::move(base)) {
  if (!doc.contains("asset")) doc["asset"] = {{"version", "2.0"}, {"generator", "sbv_make_scenes"}};
  for (const char* k : {"buffers", "bufferViews", "accessors", "meshes", "nodes", "cameras", "animations"})
    if (!doc.contains(k)) doc[k] = json::array();
  buffer = int(doc["buffers"].size());
}

namespace {

// The bytes of buffer or image `i`'s URI, read as the loader reads them.
std::vector<unsigned char> uri_bytes(const SceneFile& f, const LoadLimits& limits, const std::string& uri, const std::string& ptr) {
  std::vector<unsigned char> out;
  std::string why;
  const bool ok = uri.rfind("data:", 0) == 0
                      ? data_uri_bytes(uri, &out, &why)
                      : read_scene_resource(f.dir + "/" + uri_decode(uri), f.dir, limits.allow_outside_uris, limits.max_file_bytes, &out, &why);
  if (!ok) throw Error({f.path, ptr + "/uri"}, "cannot be read: " + why);
  return out;
}

// The image's media type from its first bytes (PNG or JPEG, all glTF allows).
std::string image_mime(const std::vector<unsigned char>& b, const std::string& file, const std::string& ptr) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  throw Error({file, ptr + "/uri"}, "is neither a PNG nor a JPEG image (expected what glTF 2.0 allows)");
}

}  // namespace

GltfBuilder GltfBuilder::from_file(const std::string& path, const LoadLimits& limits) {
  const SceneFile f = read_scene_file(path, limits);
  preflight(f, limits);
  json doc = json::parse(f.bytes.begin() + long(f.json_offset), f.bytes.begin() + long(f.json_offset + f.json_size));
  // Stage 1: every buffer into one, each start aligned to 8 bytes.
  std::string bin;
  std::vector<size_t> start;
  const json buffers = doc.value("buffers", json::array());
  for (size_t i = 0; i < buffers.size(); ++i) {
    const std::string ptr = "/buffers/" + std::to_string(i);
    std::vector<unsigned char> bytes;
    if (buffers[i].contains("uri"))
      bytes = uri_bytes(f, limits, buffers[i]["uri"].get<std::string>(), ptr);
    else if (f.glb && i == 0)
      bytes.assign(f.bytes.begin() + long(f.json_offset + f.json_size + 8), f.bytes.begin() + long(f.json_offset + f.json_size + 8 + f.bin_size));
    else
      throw Error({path, ptr}, "has no uri and is not a GLB's BIN chunk");
    while (bin.size() % 8) bin.push_back('\0');
    start.push_back(bin.size());
    const size_t len = buffers[i].value("byteLength", size_t(0));
    bin.append(reinterpret_cast<const char*>(bytes.data()), std::min(len, bytes.size()));
  }
  doc["buffers"] = json::array();
  if (doc.contains("bufferViews"))
    for (json& v : doc["bufferViews"]) {
      const size_t b = v.value("buffer", size_t(0));
      v["buffer"] = 0;
      v["byteOffset"] = v.value("byteOffset", size_t(0)) + start.at(b);
    }
  GltfBuilder g(std::move(doc));
  g.bin = std::move(bin);
  // Stage 2: images named by URIs become buffer views of that buffer.
  if (g.doc.contains("images"))
    for (size_t i = 0; i < g.doc["images"].size(); ++i) {
      json& im = g.doc["images"][i];
      if (!im.contains("uri")) continue;
      const std::string ptr = "/images/" + std::to_string(i);
      const std::vector<unsigned char> bytes = uri_bytes(f, limits, im["uri"].get<std::string>(), ptr);
      im["mimeType"] = image_mime(bytes, path, ptr);
      im["bufferView"] = g.add_view(bytes.data(), bytes.size(), 0);
      im.erase("uri");
    }
  return g;
}

int GltfBuilder::add_view(const void* data, size_t bytes, int target) {
  while (bin.size() % 4) bin.push_back('\0');
  json v = {{"buffer", buffer}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
  if (target) v["target"] = target;
  bin.append(static_cast<const char*>(data), bytes);
  doc["bufferViews"].push_back(v);
  return int(doc["bufferViews"].size()) - 1;
}

int GltfBuilder::add_floats(const std::vector<float>& v, int ncomp, int target) {
  static const char* types[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
  const size_t count = v.size() / size_t(ncomp);
  std::vector<double> mn(size_t(ncomp), 1e300), mx(size_t(ncomp), -1e300);
  for (size_t i = 0; i < count; ++i)
    for (int c = 0; c < ncomp; ++c) {
      mn[size_t(c)] = std::min(mn[size_t(c)], double(v[i * size_t(ncomp) + size_t(c)]));
      mx[size_t(c)] = std::max(mx[size_t(c)], double(v[i * size_t(ncomp) + size_t(c)]));
    }
  const int view = add_view(v.data(), v.size() * sizeof(float), target);
  doc["accessors"].push_back({{"bufferView", view}, {"componentType", 5126}, {"count", count},
                              {"type", types[ncomp]}, {"min", mn}, {"max", mx}});
  return int(doc["accessors"].size()) - 1;
}

int GltfBuilder::add_indices(const std::vector<uint32_t>& idx) {
  const int view = add_view(idx.data(), idx.size() * 4, 34963);
  doc["accessors"].push_back({{"bufferView", view}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}});
  return int(doc["accessors"].size()) - 1;
}

int GltfBuilder::add_node(json node, bool root) {
  doc["nodes"].push_back(std::move(node));
  const int n = int(doc["nodes"].size()) - 1;
  if (root) doc["scenes"][doc.value("scene", 0)]["nodes"].push_back(n);
  return n;
}

int GltfBuilder::add_material(const std::string& name, vec3 rgb) {
  if (!doc.contains("materials")) doc["materials"] = json::array();
  doc["materials"].push_back({{"name", name},
                              {"pbrMetallicRoughness", {{"baseColorFactor", {rgb.x, rgb.y, rgb.z, 1.0}},
                                                        {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}});
  return int(doc["materials"].size()) - 1;
}

int GltfBuilder::add_quad(const std::string& name, vec3 c, vec3 u, vec3 v, int material) {
  const vec3 n = glm::normalize(glm::cross(u, v));
  std::vector<float> pos, nrm;
  for (vec3 p : {c - u - v, c + u - v, c + u + v, c - u + v}) {
    pos.insert(pos.end(), {float(p.x), float(p.y), float(p.z)});
    nrm.insert(nrm.end(), {float(n.x), float(n.y), float(n.z)});
  }
  return add_mesh(name, pos, {0, 1, 2, 0, 2, 3}, nrm, material);
}

int GltfBuilder::add_mesh(const std::string& name, const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                          const std::vector<float>& normals, int material) {
  const std::string where = "mesh " + name;
  if (positions.empty() || positions.size() % 3) throw Error({where, "positions"}, "expected x, y, z per vertex, got " + std::to_string(positions.size()) + " numbers");
  const size_t nv = positions.size() / 3;
  if (!normals.empty() && normals.size() != positions.size())
    throw Error({where, "normals"}, "expected one normal per vertex (" + std::to_string(nv) + "), got " + std::to_string(normals.size() / 3));
  if (indices.size() % 3 || (indices.empty() && nv % 3))
    throw Error({where, "indices"}, "expected three per triangle");
  for (uint32_t i : indices)
    if (i >= nv) throw Error({where, "indices"}, "index " + std::to_string(i) + " is past the last vertex (" + std::to_string(nv - 1) + ")");
  json attrs = {{"POSITION", add_floats(positions, 3)}};
  if (!normals.empty()) attrs["NORMAL"] = add_floats(normals, 3);
  json prim = {{"attributes", attrs}};
  if (!indices.empty()) prim["indices"] = add_indices(indices);
  if (material >= 0) prim["material"] = material;
  doc["meshes"].push_back({{"name", name}, {"primitives", {prim}}});
  return int(doc["meshes"].size()) - 1;
}

namespace {

std::vector<float> floats(const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); }
std::vector<float> floats(const std::vector<vec3>& v) {
  std::vector<float> f;
  f.reserve(v.size() * 3);
  for (const vec3& d : v) f.insert(f.end(), {float(d.x), float(d.y), float(d.z)});
  return f;
}

}  // namespace

int GltfBuilder::add_particles(const std::string& name, const std::string& kind, double g, const Particles& ps, const json& detail,
                               const std::vector<ParticleTarget>& targets) {
  const size_t n = ps.p.size();
  const std::string where = "particles " + name;
  auto same = [&](size_t got, const char* what) {
    if (got != n && got != 0) throw Error({where, what}, "expected one value per particle (" + std::to_string(n) + "), got " + std::to_string(got));
  };
  if (ps.r.size() != n) throw Error({where, "radius"}, "expected one value per particle (" + std::to_string(n) + "), got " + std::to_string(ps.r.size()));
  if (ps.tau.size() != n) throw Error({where, "density"}, "expected one value per particle (" + std::to_string(n) + "), got " + std::to_string(ps.tau.size()));
  same(ps.albedo.size(), "albedo"), same(ps.temperature.size(), "temperature"), same(ps.detail_at.size(), "detail"), same(ps.color.size(), "color");
  json attrs = {{"POSITION", add_floats(floats(ps.p), 3)}, {"_SBV_RADIUS", add_floats(floats(ps.r), 1)}, {"_SBV_DENSITY", add_floats(floats(ps.tau), 1)}};
  if (!ps.albedo.empty()) attrs["_SBV_ALBEDO"] = add_floats(floats(ps.albedo), 1);
  if (!ps.temperature.empty()) attrs["_SBV_TEMPERATURE"] = add_floats(floats(ps.temperature), 1);
  if (!ps.detail_at.empty()) attrs["_SBV_DETAIL"] = add_floats(floats(ps.detail_at), 3);
  if (!ps.color.empty()) attrs["COLOR_0"] = add_floats(floats(ps.color), 3);
  json params = {{"kind", kind}, {"g", g}};
  if (!detail.is_null()) params["detail"] = detail;
  json prim = {{"attributes", attrs}, {"mode", 0}, {"extensions", {{"SBV_particles", params}}}};
  use_extension("SBV_particles");
  for (size_t k = 0; k < targets.size(); ++k) {
    const ParticleTarget& t = targets[k];
    const std::string tw = where + " target " + std::to_string(k);
    for (auto [got, what] : {std::pair{t.p.size(), "position"}, {t.r.size(), "radius"}, {t.tau.size(), "density"},
                             {t.albedo.size(), "albedo"}, {t.temperature.size(), "temperature"}})
      if (got != n && got != 0) throw Error({tw, what}, "expected one delta per particle (" + std::to_string(n) + "), got " + std::to_string(got));
    json jt = json::object();
    if (!t.p.empty()) jt["POSITION"] = add_floats(floats(t.p), 3);
    if (!t.r.empty()) jt["_SBV_RADIUS"] = add_floats(floats(t.r), 1);
    if (!t.tau.empty()) jt["_SBV_DENSITY"] = add_floats(floats(t.tau), 1);
    if (!t.albedo.empty()) jt["_SBV_ALBEDO"] = add_floats(floats(t.albedo), 1);
    if (!t.temperature.empty()) jt["_SBV_TEMPERATURE"] = add_floats(floats(t.temperature), 1);
    prim["targets"].push_back(jt);
  }
  doc["meshes"].push_back({{"name", name}, {"primitives", {prim}}});
  return int(doc["meshes"].size()) - 1;
}

int GltfBuilder::add_camera(const std::string& name, double yfov, double aspect, double znear, double zfar) {
  json p = {{"yfov", yfov}, {"aspectRatio", aspect}, {"znear", znear}};
  if (aspect <= 0) p.erase("aspectRatio");
  if (zfar > 0) p["zfar"] = zfar;
  doc["cameras"].push_back({{"name", name}, {"type", "perspective"}, {"perspective", p}});
  return int(doc["cameras"].size()) - 1;
}

int GltfBuilder::add_light(const std::string& name, const std::string& type, vec3 color, double intensity, double range,
                           double inner_cone, double outer_cone) {
  if (type != "directional" && type != "point" && type != "spot")
    throw Error({"light " + name, "type"}, "expected directional, point or spot, got \"" + type + "\"");
  json l = {{"name", name}, {"type", type}, {"intensity", intensity}, {"color", {color.x, color.y, color.z}}};
  if (range > 0 && type != "directional") l["range"] = range;
  if (type == "spot") l["spot"] = {{"innerConeAngle", inner_cone}, {"outerConeAngle", outer_cone}};
  json& lights = doc["extensions"]["KHR_lights_punctual"]["lights"];
  if (!lights.is_array()) lights = json::array();
  lights.push_back(l);
  use_extension("KHR_lights_punctual");
  return int(lights.size()) - 1;
}

void GltfBuilder::add_sun(vec3 travel, double intensity) {
  // A directional light shines along the node's -Z: rotate -Z onto `travel`.
  const quat q = rotation_onto(vec3(0, 0, -1), glm::normalize(travel));
  const int light = add_light("sun", "directional", vec3(1.0, 0.97, 0.9), intensity);
  add_node({{"name", "sun"}, {"rotation", {q.x, q.y, q.z, q.w}}, {"extensions", {{"KHR_lights_punctual", {{"light", light}}}}}});
}

void GltfBuilder::add_channel(const std::string& animation, int node, const std::string& path, const std::vector<float>& times,
                              const std::vector<float>& values, const std::string& interpolation) {
  const std::string where = "animation " + animation;
  if (times.empty()) throw Error({where, "times"}, "expected at least one key");
  for (size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1])) throw Error({where, "times"}, "expected increasing times, got " + std::to_string(times[i - 1]) + " then " + std::to_string(times[i]));
  if (times[0] < 0) throw Error({where, "times"}, "expected times >= 0");
  const size_t per = path == "translation" || path == "scale" ? 3 : path == "rotation" ? 4 : 0;
  if (path != "weights" && per == 0) throw Error({where, "path"}, "expected translation, rotation, scale or weights, got \"" + path + "\"");
  if (per && values.size() != times.size() * per)
    throw Error({where, path}, "expected " + std::to_string(per) + " numbers per key, got " + std::to_string(values.size()) + " for " + std::to_string(times.size()) + " keys");
  if (!per && (values.empty() || values.size() % times.size()))
    throw Error({where, path}, "expected the same number of weights for each of the " + std::to_string(times.size()) + " keys");
  json* anim = nullptr;
  for (json& a : doc["animations"])
    if (a.value("name", "") == animation) anim = &a;
  if (!anim) {
    doc["animations"].push_back({{"name", animation}, {"channels", json::array()}, {"samplers", json::array()}});
    anim = &doc["animations"].back();
  }
  const int in = add_floats(times, 1, 0);
  const int out = add_floats(values, per ? int(per) : 1, 0);
  if (!per) doc["accessors"][size_t(out)]["count"] = values.size();
  (*anim)["samplers"].push_back({{"input", in}, {"output", out}, {"interpolation", interpolation}});
  (*anim)["channels"].push_back({{"sampler", (*anim)["samplers"].size() - 1}, {"target", {{"node", node}, {"path", path}}}});
}

void GltfBuilder::use_extension(const std::string& name) {
  auto& used = doc["extensionsUsed"];
  if (!used.is_array()) used = json::array();
  for (const auto& u : used)
    if (u == name) return;
  used.push_back(name);
}

namespace {

json finished(json doc, size_t bin_size, const std::string* uri) {
  json b = {{"byteLength", bin_size}};
  if (uri) b["uri"] = *uri;
  doc["buffers"].push_back(b);
  for (const char* k : {"animations", "cameras"})
    if (doc[k].empty()) doc.erase(k);
  return doc;
}

void put_u32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(char((v >> (8 * i)) & 0xFF));
}

}  // namespace

std::string GltfBuilder::finish() {
  while (bin.size() % 4) bin.push_back('\0');
  const std::string uri = "data:application/octet-stream;base64," + base64(bin);
  return finished(doc, bin.size(), &uri).dump(1) + "\n";
}

std::string GltfBuilder::finish_glb() {
  while (bin.size() % 4) bin.push_back('\0');
  // The BIN chunk is buffer 0 of a GLB: move this builder's buffer first.
  json d = doc;
  if (buffer != 0) throw Error({"glb", "buffers"}, "a GLB's BIN chunk must be buffer 0; this document has other buffers first");
  std::string text = finished(d, bin.size(), nullptr).dump();
  while (text.size() % 4) text.push_back(' ');
  std::string out;
  put_u32(out, 0x46546C67u), put_u32(out, 2), put_u32(out, uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  put_u32(out, uint32_t(text.size())), put_u32(out, 0x4E4F534Au);
  out += text;
  put_u32(out, uint32_t(bin.size())), put_u32(out, 0x004E4942u);
  out += bin;
  return out;
}

void GltfBuilder::write(const std::string& path) {
  const bool glb = path.size() >= 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
  write_file_atomic(path, glb ? finish_glb() : finish());
}

void check_particles(const std::string& name, const std::string& kind, double g, const GltfBuilder::Particles& ps) {
  const std::string where = "particles " + name;
  if (kind != "smoke" && kind != "dust" && kind != "fire")
    throw Error({where, "kind"}, "expected smoke, dust or fire, got \"" + kind + "\"");
  if (!(g > -1.0 && g < 1.0)) throw Error({where, "g"}, "expected a phase asymmetry in (-1, 1), got " + std::to_string(g));
  auto each = [&](const std::vector<double>& v, const char* what, auto ok, const char* expected) {
    for (size_t i = 0; i < v.size(); ++i)
      if (!ok(v[i])) throw Error({where, what}, "particle " + std::to_string(i) + " is " + std::to_string(v[i]) + ": expected " + expected);
  };
  for (size_t i = 0; i < ps.p.size(); ++i)
    if (!std::isfinite(ps.p[i].x) || !std::isfinite(ps.p[i].y) || !std::isfinite(ps.p[i].z))
      throw Error({where, "position"}, "particle " + std::to_string(i) + " is not finite");
  each(ps.r, "radius", [](double v) { return std::isfinite(v) && v > 0; }, "a finite radius > 0");
  each(ps.tau, "density", [](double v) { return std::isfinite(v) && v >= 0; }, "a finite density >= 0");
  each(ps.albedo, "albedo", [](double v) { return v >= 0 && v <= 1; }, "an albedo in [0, 1]");
  each(ps.temperature, "temperature", [](double v) { return std::isfinite(v) && v > 0; }, "a temperature > 0 K");
  if (kind == "fire" && ps.temperature.empty()) throw Error({where, "temperature"}, "fire needs a temperature per particle (kelvin)");
}

ParticleKeyframes particle_keyframes(const std::vector<GltfBuilder::Particles>& frames, const std::vector<double>& times) {
  if (frames.empty() || frames.size() != times.size())
    throw Error({"keyframes", "times"}, "expected one time per frame, got " + std::to_string(times.size()) + " for " + std::to_string(frames.size()) + " frames");
  const GltfBuilder::Particles& b = frames[0];
  ParticleKeyframes k;
  k.base = b;
  for (size_t f = 1; f < frames.size(); ++f) {
    const GltfBuilder::Particles& fr = frames[f];
    const std::string where = "keyframes frame " + std::to_string(f);
    if (fr.p.size() != b.p.size()) throw Error({where, "position"}, "expected " + std::to_string(b.p.size()) + " particles as in frame 0, got " + std::to_string(fr.p.size()));
    GltfBuilder::ParticleTarget t;
    auto delta = [&](const auto& now, const auto& base, auto* out, const char* what, bool keep = false) {
      if (now.size() != base.size()) throw Error({where, what}, "expected the lists of frame 0 (" + std::to_string(base.size()) + " values), got " + std::to_string(now.size()));
      out->resize(now.size());
      bool moves = false;
      for (size_t i = 0; i < now.size(); ++i) (*out)[i] = now[i] - base[i], moves = moves || now[i] != base[i];
      if (!moves && !keep) out->clear();  // a target keeps POSITION: glTF wants one attribute
    };
    delta(fr.p, b.p, &t.p, "position", true), delta(fr.r, b.r, &t.r, "radius"), delta(fr.tau, b.tau, &t.tau, "density");
    delta(fr.albedo, b.albedo, &t.albedo, "albedo"), delta(fr.temperature, b.temperature, &t.temperature, "temperature");
    k.targets.push_back(std::move(t));
  }
  const size_t nt = k.targets.size();
  for (size_t f = 0; f < frames.size(); ++f) {
    k.times.push_back(float(times[f]));
    for (size_t t = 0; t < nt; ++t) k.weights.push_back(f == t + 1 ? 1.0f : 0.0f);
  }
  return k;
}

quat rotation_onto(vec3 from, vec3 to) { return glm::rotation(from, to); }

json look_at_rotation(vec3 eye, vec3 target, vec3 up) {
  const mat4 view = glm::lookAt(eye, target, up);  // camera_from_world
  const quat q = glm::quat_cast(glm::inverse(mat3(view)));
  return {q.x, q.y, q.z, q.w};
}

}  // namespace sbv
