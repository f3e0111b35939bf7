// A small glTF 2.0 writer used by the scene generator and by the tests
// (which build malformed variants of valid files). Header-only.
#pragma once

#include "math/math.h"
#include "util/base64.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace sbv::scenes {

using nlohmann::json;
using sbv::vec3;

// Deterministic generator (xorshift64*), identical on every platform.
struct Rng {
  uint64_t s;
  double uniform() {  // [0, 1)
    s ^= s >> 12; s ^= s << 25; s ^= s >> 27;
    return double((s * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
  }
  double range(double a, double b) { return a + (b - a) * uniform(); }
};

using sbv::base64;

// Appends accessors, meshes, nodes to a glTF document; the binary data
// goes into one new buffer, embedded as a data URI.
struct Builder {
  json doc;
  std::string bin;
  int buffer = 0;

  explicit Builder(json base = json::object()) : doc(std::move(base)) {
    if (!doc.contains("asset")) doc["asset"] = {{"version", "2.0"}, {"generator", "sbv_make_scenes"}};
    for (const char* k : {"buffers", "bufferViews", "accessors", "meshes", "nodes", "cameras", "animations"})
      if (!doc.contains(k)) doc[k] = json::array();
    buffer = int(doc["buffers"].size());
  }

  int add_view(const void* data, size_t bytes, int target) {
    while (bin.size() % 4) bin.push_back('\0');
    json v = {{"buffer", buffer}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    doc["bufferViews"].push_back(v);
    return int(doc["bufferViews"].size()) - 1;
  }

  // Float accessor of `ncomp` components; min/max written (POSITION needs them).
  int add_floats(const std::vector<float>& v, int ncomp, int target = 34962) {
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

  int add_indices(const std::vector<uint32_t>& idx) {
    const int view = add_view(idx.data(), idx.size() * 4, 34963);
    doc["accessors"].push_back({{"bufferView", view}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}});
    return int(doc["accessors"].size()) - 1;
  }

  int add_node(json node, bool root = true) {
    doc["nodes"].push_back(std::move(node));
    const int n = int(doc["nodes"].size()) - 1;
    if (root) doc["scenes"][0]["nodes"].push_back(n);
    return n;
  }

  int add_material(const std::string& name, vec3 rgb) {
    if (!doc.contains("materials")) doc["materials"] = json::array();
    doc["materials"].push_back({{"name", name},
                                {"pbrMetallicRoughness", {{"baseColorFactor", {rgb.x, rgb.y, rgb.z, 1.0}},
                                                          {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}});
    return int(doc["materials"].size()) - 1;
  }

  // An axis-aligned quad (two triangles), normal n, centred at c,
  // spanning +-hu along u and +-hv along v. Counter-clockwise seen from n.
  int add_quad(const std::string& name, vec3 c, vec3 u, vec3 v, int material) {
    const vec3 n = glm::normalize(glm::cross(u, v));
    std::vector<float> pos, nrm;
    for (vec3 p : {c - u - v, c + u - v, c + u + v, c - u + v}) {
      pos.insert(pos.end(), {float(p.x), float(p.y), float(p.z)});
      nrm.insert(nrm.end(), {float(n.x), float(n.y), float(n.z)});
    }
    const int ip = add_floats(pos, 3), in = add_floats(nrm, 3), ii = add_indices({0, 1, 2, 0, 2, 3});
    doc["meshes"].push_back({{"name", name},
                             {"primitives", {{{"attributes", {{"POSITION", ip}, {"NORMAL", in}}}, {"indices", ii}, {"material", material}}}}});
    return int(doc["meshes"].size()) - 1;
  }

  struct Particles {
    std::vector<vec3> p;
    std::vector<double> r, tau, albedo, temperature;
    std::vector<vec3> detail_at;  // _SBV_DETAIL: u, v offset, start time (with `detail`)
  };

  // A morph target of a particle primitive: per-particle deltas, each list
  // empty where the target leaves that attribute alone.
  struct ParticleTarget {
    std::vector<vec3> p;
    std::vector<double> r, tau, albedo, temperature;
  };

  // A POINTS primitive with the SBV_particles extension (README: Particle
  // schema); `detail`: its extension's detail object, or null.
  int add_particles(const std::string& name, const std::string& kind, double g, const Particles& ps, const json& detail = nullptr,
                    const std::vector<ParticleTarget>& targets = {}) {
    std::vector<float> pos, rad, den, alb, tem, det;
    for (size_t i = 0; i < ps.p.size(); ++i) {
      pos.insert(pos.end(), {float(ps.p[i].x), float(ps.p[i].y), float(ps.p[i].z)});
      rad.push_back(float(ps.r[i]));
      den.push_back(float(ps.tau[i]));
      if (!ps.albedo.empty()) alb.push_back(float(ps.albedo[i]));
      if (!ps.temperature.empty()) tem.push_back(float(ps.temperature[i]));
      if (!ps.detail_at.empty()) det.insert(det.end(), {float(ps.detail_at[i].x), float(ps.detail_at[i].y), float(ps.detail_at[i].z)});
    }
    json attrs = {{"POSITION", add_floats(pos, 3)}, {"_SBV_RADIUS", add_floats(rad, 1)}, {"_SBV_DENSITY", add_floats(den, 1)}};
    if (!alb.empty()) attrs["_SBV_ALBEDO"] = add_floats(alb, 1);
    if (!tem.empty()) attrs["_SBV_TEMPERATURE"] = add_floats(tem, 1);
    if (!det.empty()) attrs["_SBV_DETAIL"] = add_floats(det, 3);
    json params = {{"kind", kind}, {"g", g}};
    if (!detail.is_null()) params["detail"] = detail;
    json prim = {{"attributes", attrs}, {"mode", 0}, {"extensions", {{"SBV_particles", params}}}};
    use_extension("SBV_particles");
    for (const ParticleTarget& t : targets) {
      auto scalars = [&](const std::vector<double>& v) {
        std::vector<float> f(v.begin(), v.end());
        return add_floats(f, 1);
      };
      json jt = json::object();
      if (!t.p.empty()) {
        std::vector<float> f;
        for (const vec3& d : t.p) f.insert(f.end(), {float(d.x), float(d.y), float(d.z)});
        jt["POSITION"] = add_floats(f, 3);
      }
      if (!t.r.empty()) jt["_SBV_RADIUS"] = scalars(t.r);
      if (!t.tau.empty()) jt["_SBV_DENSITY"] = scalars(t.tau);
      if (!t.albedo.empty()) jt["_SBV_ALBEDO"] = scalars(t.albedo);
      if (!t.temperature.empty()) jt["_SBV_TEMPERATURE"] = scalars(t.temperature);
      prim["targets"].push_back(jt);
    }
    doc["meshes"].push_back({{"name", name}, {"primitives", {prim}}});
    return int(doc["meshes"].size()) - 1;
  }

  int add_camera(const std::string& name, double yfov, double aspect, double znear, double zfar) {
    json p = {{"yfov", yfov}, {"aspectRatio", aspect}, {"znear", znear}};
    if (zfar > 0) p["zfar"] = zfar;
    doc["cameras"].push_back({{"name", name}, {"type", "perspective"}, {"perspective", p}});
    return int(doc["cameras"].size()) - 1;
  }

  void add_sun(vec3 travel, double intensity) {
    // A directional light shines along the node's -Z: rotate -Z onto `travel`.
    const sbv::quat q = glm::rotation(vec3(0, 0, -1), glm::normalize(travel));
    doc["extensions"]["KHR_lights_punctual"]["lights"] = {{{"name", "sun"}, {"type", "directional"}, {"intensity", intensity},
                                                           {"color", {1.0, 0.97, 0.9}}}};
    add_node({{"name", "sun"}, {"rotation", {q.x, q.y, q.z, q.w}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    use_extension("KHR_lights_punctual");
  }

  // Lists `name` in extensionsUsed (once; never in extensionsRequired, so
  // other viewers still load the file).
  void use_extension(const std::string& name) {
    auto& used = doc["extensionsUsed"];
    if (!used.is_array()) used = json::array();
    for (const auto& u : used)
      if (u == name) return;
    used.push_back(name);
  }

  std::string finish() {
    while (bin.size() % 4) bin.push_back('\0');
    doc["buffers"].push_back({{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}});
    for (const char* k : {"animations", "cameras"})
      if (doc[k].empty()) doc.erase(k);
    return doc.dump(1) + "\n";
  }
};

// Rotation (glTF x, y, z, w) that turns a camera at `eye` to look at `target`.
inline json look_at(vec3 eye, vec3 target) {
  const sbv::mat4 view = glm::lookAt(eye, target, vec3(0, 1, 0));  // camera_from_world
  const sbv::quat q = glm::quat_cast(glm::inverse(sbv::mat3(view)));
  return {q.x, q.y, q.z, q.w};
}

// An empty document with one (empty) scene.
inline json new_doc() {
  return {{"asset", {{"version", "2.0"}, {"generator", "sbv_make_scenes"}}}, {"scene", 0}, {"scenes", {{{"nodes", json::array()}}}}};
}

}  // namespace sbv::scenes
