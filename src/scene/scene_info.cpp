#include <sbv/scene/scene_info.h>

#include <sbv/scene/animation.h>
#include <sbv/util/error.h>

#include <cstdio>
#include <map>

namespace sbv {

namespace {

nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

// The mesh instances, and their triangles in all.
nlohmann::json instances_json(const Scene& scene, size_t* triangles) {
  nlohmann::json instances = nlohmann::json::array();
  for (const auto& inst : scene.instances) {
    const Mesh& m = scene.meshes[inst.mesh];
    *triangles += triangle_count(m);
    instances.push_back({{"node", scene.nodes[inst.node].name},
                         {"mesh", m.gltf_mesh},
                         {"primitive", m.gltf_primitive},
                         {"triangles", triangle_count(m)}});
  }
  return instances;
}

// Which attributes a system's morph targets move, and whether an
// animation weighs them.
nlohmann::json morph_json(const Scene& scene, const ParticleSystem& ps) {
  std::vector<std::string> moved;
  // The names the file uses (the extension's, or the older form's).
  auto add = [&](bool any, const char* name) {
    if (any) moved.push_back(std::string(name) == "POSITION" ? name : ps.attribute_prefix + name);
  };
  bool pos = false, rad = false, den = false, alb = false, tem = false;
  for (const ParticleMorphTarget& t : ps.targets) {
    pos |= !t.position.empty(), rad |= !t.radius.empty(), den |= !t.density.empty();
    alb |= !t.albedo.empty(), tem |= !t.temperature.empty();
  }
  add(pos, "POSITION"), add(rad, "RADIUS"), add(den, "DENSITY"), add(alb, "ALBEDO"), add(tem, "TEMPERATURE");
  bool animated = false;
  for (const auto& a : scene.animations)
    for (const auto& ch : a.channels) animated |= ch.path == AnimPath::weights && ch.node == ps.node;
  return {{"targets", ps.targets.size()}, {"attributes", moved}, {"weights", scene.nodes[ps.node].weights}, {"animated", animated}};
}

// The particle systems, and their particles per kind.
nlohmann::json systems_json(const Scene& scene, std::map<std::string, size_t>* per_kind) {
  nlohmann::json systems = nlohmann::json::array();
  for (const auto& ps : scene.particles) {
    (*per_kind)[to_string(ps.kind)] += ps.positions.size();
    systems.push_back({{"name", ps.name},
                       {"node", scene.nodes[ps.node].name},
                       {"kind", to_string(ps.kind)},
                       {"g", ps.g},
                       {"count", ps.positions.size()}});
    if (ps.detail.texture >= 0)
      systems.back()["detail"] = {{"texture", ps.detail.texture}, {"scale", ps.detail.scale}, {"amplitude", ps.detail.amplitude}, {"T1", ps.detail.t1}};
    if (!ps.targets.empty()) systems.back()["morph"] = morph_json(scene, ps);
  }
  return systems;
}

nlohmann::json cameras_json(const Scene& scene) {
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : scene.cameras) {
    nlohmann::json cj = {{"name", c.name},
                         {"type", to_string(c.type)},
                         {"znear", c.znear},
                         {"zfar", number_or_null(c.zfar)},
                         {"animated", c.node >= 0 && node_is_animated(scene, c.node)},
                         {"default", c.node < 0}};
    if (c.type == CameraType::perspective) {
      cj["yfov_deg"] = c.yfov * 180.0 / pi;
      cj["aspect"] = c.aspect > 0 ? nlohmann::json(c.aspect) : nlohmann::json(nullptr);
    }
    cams.push_back(cj);
  }
  return cams;
}

// Nodes whose world transform at t = 0 is singular (a scale of 0): their
// meshes have no area and their particles no volume, so nothing is drawn.
nlohmann::json degenerate_json(const Scene& scene) {
  nlohmann::json degenerate = nlohmann::json::array();
  const std::vector<mat4> world = world_from_nodes(scene, 0.0);
  std::vector<bool> listed(scene.nodes.size(), false);
  auto check = [&](int node, const std::string& what) {
    if (node < 0 || listed[size_t(node)]) return;
    const double det = linear_det(world[size_t(node)]);
    if (det != 0.0 && std::isfinite(det)) return;
    listed[size_t(node)] = true;
    degenerate.push_back("/nodes/" + std::to_string(node) + ": singular transform (determinant " +
                         (std::isfinite(det) ? std::string("0") : std::string("not finite")) + ") at t = 0: its " + what +
                         " is not drawn");
  };
  for (const auto& inst : scene.instances) check(inst.node, "mesh");
  for (const auto& ps : scene.particles) check(ps.node, "particle system");
  return degenerate;
}

}  // namespace

nlohmann::json scene_info(const Scene& scene) {
  using nlohmann::json;
  json j;
  j["file"] = scene.path;
  j["nodes"] = scene.nodes.size();
  j["meshes"] = scene.meshes.size();
  size_t tris = 0;
  j["instances"] = instances_json(scene, &tris);
  j["triangles"] = tris;
  std::map<std::string, size_t> per_kind = {{"smoke", 0}, {"dust", 0}, {"fire", 0}};
  j["particle_systems"] = systems_json(scene, &per_kind);
  json details = json::array();
  for (const DetailTexture& d : scene.details)
    details.push_back({{"image", d.image}, {"width", d.width}, {"height", d.height}, {"frames", d.frames}, {"fps", d.fps}});
  j["detail_textures"] = details;
  j["particles"] = {{"total", particle_count(scene)}, {"smoke", per_kind["smoke"]}, {"dust", per_kind["dust"]}, {"fire", per_kind["fire"]}};
  j["cameras"] = cameras_json(scene);
  json lights = json::array();
  for (const auto& l : scene.lights)
    lights.push_back({{"name", l.name}, {"type", to_string(l.type)}, {"intensity", l.intensity},
                      {"color", {l.color.x, l.color.y, l.color.z}}, {"placed", l.node >= 0}});
  j["lights"] = lights;
  json anims = json::array();
  for (const auto& a : scene.animations)
    anims.push_back({{"name", a.name}, {"channels", a.channels.size()}, {"start", a.start}, {"end", a.end},
                     {"duration", a.end - a.start}});
  j["animations"] = anims;
  const Bounds3 b = world_bounds(scene, 0.0);
  if (empty(b)) j["bounds"] = nullptr;
  else j["bounds"] = {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
  j["degenerate"] = degenerate_json(scene);
  j["ignored"] = scene.ignored;
  j["warnings"] = scene.warnings;
  return j;
}

std::string scene_info_text(const nlohmann::json& j) {
  std::string s;
  char line[512];
  auto add = [&](const std::string& x) { s += x + "\n"; };
  add("file        " + printable(j["file"].get<std::string>()));
  std::snprintf(line, sizeof line, "nodes       %zu", j["nodes"].get<size_t>()); add(line);
  std::snprintf(line, sizeof line, "meshes      %zu primitives, %zu instances, %zu triangles (instanced)",
                j["meshes"].get<size_t>(), j["instances"].size(), j["triangles"].get<size_t>());
  add(line);
  const auto& p = j["particles"];
  std::snprintf(line, sizeof line, "particles   %zu in %zu systems (smoke %zu, dust %zu, fire %zu)", p["total"].get<size_t>(),
                j["particle_systems"].size(), p["smoke"].get<size_t>(), p["dust"].get<size_t>(), p["fire"].get<size_t>());
  add(line);
  for (const auto& d : j["detail_textures"]) {
    std::snprintf(line, sizeof line, "detail      image %d: %d frames of %dx%d at %g fps", d["image"].get<int>(), d["frames"].get<int>(),
                  d["width"].get<int>(), d["height"].get<int>(), d["fps"].get<double>());
    add(line);
  }
  for (const auto& ps : j["particle_systems"]) {
    if (!ps.contains("morph")) continue;
    const auto& m = ps["morph"];
    std::string attrs;
    for (const auto& a : m["attributes"]) attrs += (attrs.empty() ? "" : ", ") + a.get<std::string>();
    std::snprintf(line, sizeof line, "morph       '%s' %zu target(s) moving %s, weights %s", printable(ps["name"].get<std::string>()).c_str(),
                  m["targets"].get<size_t>(), attrs.empty() ? "nothing" : attrs.c_str(), m["animated"].get<bool>() ? "animated" : "fixed");
    add(line);
  }
  for (const auto& c : j["cameras"]) {
    if (c["type"] == "perspective")
      std::snprintf(line, sizeof line, "camera      '%s' perspective yfov %.2f deg, near %g, far %s%s%s",
                    printable(c["name"].get<std::string>()).c_str(), c["yfov_deg"].get<double>(), c["znear"].get<double>(),
                    c["zfar"].is_null() ? "inf" : std::to_string(c["zfar"].get<double>()).c_str(),
                    c["animated"].get<bool>() ? ", animated" : "", c["default"].get<bool>() ? " (sbv default)" : "");
    else
      std::snprintf(line, sizeof line, "camera      '%s' orthographic (not renderable)", printable(c["name"].get<std::string>()).c_str());
    add(line);
  }
  for (const auto& l : j["lights"]) add("light       '" + printable(l["name"].get<std::string>()) + "' " + printable(l["type"].get<std::string>()));
  for (const auto& a : j["animations"]) {
    std::snprintf(line, sizeof line, "animation   '%s' %zu channels, %.3f s", printable(a["name"].get<std::string>()).c_str(),
                  a["channels"].get<size_t>(), a["duration"].get<double>());
    add(line);
  }
  if (!j["bounds"].is_null()) {
    const auto& mn = j["bounds"]["min"];
    const auto& mx = j["bounds"]["max"];
    std::snprintf(line, sizeof line, "bounds      [%g %g %g] .. [%g %g %g]", mn[0].get<double>(), mn[1].get<double>(),
                  mn[2].get<double>(), mx[0].get<double>(), mx[1].get<double>(), mx[2].get<double>());
    add(line);
  }
  for (const auto& i : j["degenerate"]) add("degenerate  " + printable(i.get<std::string>()));
  for (const auto& i : j["ignored"]) add("ignored     " + printable(i.get<std::string>()));
  for (const auto& i : j["warnings"]) add("warning     " + printable(i.get<std::string>()));
  return s;
}

}  // namespace sbv
