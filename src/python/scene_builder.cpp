// sbv.SceneBuilder: a scene from numpy arrays, written as glTF or GLB with
// SBV_particles (docs/your-own-scene.md). A thin layer over the library's
// GltfBuilder (src/scene/gltf_write.h): arrays become its lists, and what
// it refuses is an sbv.Error naming the system and the attribute.
#include <sbv/scene/gltf_write.h>
#include <sbv/util/error.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace py = pybind11;

namespace {

using sbv::GltfBuilder;
using sbv::vec3;
using json = nlohmann::json;
using Floats = py::array_t<double, py::array::c_style | py::array::forcecast>;

// An (N, 3) array (or a flat 3N one) as N points.
std::vector<vec3> points(const py::object& o, const std::string& where, const char* what) {
  if (o.is_none()) return {};
  const Floats a = Floats::ensure(o);
  if (!a || a.size() % 3 != 0 || (a.ndim() == 2 && a.shape(1) != 3) || a.ndim() > 2)
    throw sbv::Error({where, what}, "expected an array of shape (N, 3)");
  std::vector<vec3> out(size_t(a.size() / 3));
  const double* d = a.data();
  for (size_t i = 0; i < out.size(); ++i) out[i] = vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
  return out;
}

// A per-particle list: an array of n values, or one number for all.
std::vector<double> values(const py::object& o, size_t n, const std::string& where, const char* what) {
  if (o.is_none()) return {};
  const Floats a = Floats::ensure(o);
  if (!a) throw sbv::Error({where, what}, "expected a number or an array of " + std::to_string(n));
  if (a.ndim() == 0 || a.size() == 1) return std::vector<double>(n, a.data()[0]);
  if (a.ndim() != 1 || size_t(a.size()) != n)
    throw sbv::Error({where, what}, "expected one value per particle (" + std::to_string(n) + "), got an array of " + std::to_string(a.size()));
  return std::vector<double>(a.data(), a.data() + a.size());
}

std::vector<float> flat(const py::object& o, const std::string& where, const char* what) {
  if (o.is_none()) return {};
  const Floats a = Floats::ensure(o);
  if (!a) throw sbv::Error({where, what}, "expected an array of numbers");
  return std::vector<float>(a.data(), a.data() + a.size());
}

// One system's lists from keyword arguments (positions, radius, ...).
GltfBuilder::Particles particles_of(const py::dict& d, const std::string& where) {
  GltfBuilder::Particles ps;
  if (!d.contains("positions")) throw sbv::Error({where, "positions"}, "expected the particles' positions, an (N, 3) array");
  ps.p = points(d["positions"], where, "positions");
  const size_t n = ps.p.size();
  auto get = [&](const char* k) { return d.contains(k) ? py::object(d[k]) : py::object(py::none()); };
  ps.r = values(get("radius"), n, where, "radius");
  ps.tau = values(get("density"), n, where, "density");
  ps.albedo = values(get("albedo"), n, where, "albedo");
  ps.temperature = values(get("temperature"), n, where, "temperature");
  ps.color = points(get("color"), where, "color");
  ps.detail_at = points(get("detail"), where, "detail");
  if (ps.r.empty()) throw sbv::Error({where, "radius"}, "expected a radius per particle (or one for all)");
  if (ps.tau.empty()) throw sbv::Error({where, "density"}, "expected a density per particle (or one for all)");
  return ps;
}

// A node's transform from translation / rotation (x, y, z, w) / scale or a
// column-major 4x4 matrix.
void place(json& node, const py::object& translation, const py::object& rotation, const py::object& scale, const py::object& matrix,
           const std::string& where) {
  auto vec = [&](const py::object& o, size_t n, const char* what) {
    const std::vector<float> v = flat(o, where, what);
    if (!v.empty() && v.size() != n) throw sbv::Error({where, what}, "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
    for (float x : v)
      if (!std::isfinite(x)) throw sbv::Error({where, what}, "expected finite numbers");
    return std::vector<double>(v.begin(), v.end());
  };
  if (!matrix.is_none()) {
    const Floats m = Floats::ensure(matrix);
    if (!m || m.size() != 16) throw sbv::Error({where, "matrix"}, "expected a 4x4 matrix");
    // numpy's (4, 4) is row-major, glTF's matrix column-major.
    std::vector<double> cm(16);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) cm[size_t(c * 4 + r)] = m.data()[r * 4 + c];
    node["matrix"] = cm;
  }
  if (auto t = vec(translation, 3, "translation"); !t.empty()) node["translation"] = t;
  if (auto r = vec(rotation, 4, "rotation"); !r.empty()) node["rotation"] = r;
  if (auto s = vec(scale, 3, "scale"); !s.empty()) node["scale"] = s;
}

class PyBuilder {
 public:
  explicit PyBuilder(const py::object& base)
      : b_(base.is_none() ? GltfBuilder(new_doc()) : GltfBuilder::from_file(py::str(base).cast<std::string>())) {
    if (!b_.doc.contains("scenes") || b_.doc["scenes"].empty()) b_.doc["scenes"] = json::array({{{"nodes", json::array()}}}), b_.doc["scene"] = 0;
    b_.doc["asset"]["generator"] = "sbv.SceneBuilder";
  }

  int add_particles(const std::string& name, const std::string& kind, double g, const py::kwargs& kw) {
    const std::string where = "particles " + name;
    py::dict d;
    for (auto item : kw) d[item.first] = item.second;
    std::vector<std::string> known = {"positions", "radius", "density", "albedo", "temperature", "color", "detail", "targets",
                                      "weights", "keyframes", "times", "translation", "rotation", "scale", "matrix"};
    for (auto item : kw) {
      const std::string k = py::str(item.first);
      if (std::find(known.begin(), known.end(), k) == known.end()) throw sbv::Error({where, k}, "unknown argument (expected one of positions, radius, density, albedo, temperature, color, targets, weights, keyframes, times, translation, rotation, scale, matrix)");
    }
    GltfBuilder::Particles ps = particles_of(d, where);
    std::vector<GltfBuilder::ParticleTarget> targets;
    std::vector<float> times, weights;
    if (d.contains("keyframes")) {
      if (d.contains("targets")) throw sbv::Error({where, "keyframes"}, "give keyframes or targets, not both");
      std::vector<GltfBuilder::Particles> frames{ps};
      for (const py::handle f : d["keyframes"].cast<py::list>()) {
        py::dict fd = f.cast<py::dict>();
        for (const char* k : {"positions", "radius", "density", "albedo", "temperature"})  // unchanged lists carry over
          if (!fd.contains(k) && d.contains(k)) fd[k] = d[k];
        frames.push_back(particles_of(fd, where + " keyframe " + std::to_string(frames.size())));
      }
      if (!d.contains("times")) throw sbv::Error({where, "times"}, "expected a time (seconds) for the base and each keyframe");
      const sbv::ParticleKeyframes k = sbv::particle_keyframes(frames, d["times"].cast<std::vector<double>>());
      targets = k.targets, times = k.times, weights = k.weights;
    } else if (d.contains("targets")) {
      for (const py::handle t : d["targets"].cast<py::list>()) {
        const py::dict td = t.cast<py::dict>();
        const std::string tw = where + " target " + std::to_string(targets.size());
        auto get = [&](const char* k) { return td.contains(k) ? py::object(td[k]) : py::object(py::none()); };
        GltfBuilder::ParticleTarget pt;
        pt.p = points(get("positions"), tw, "positions");
        const size_t n = ps.p.size();
        pt.r = values(get("radius"), n, tw, "radius"), pt.tau = values(get("density"), n, tw, "density");
        pt.albedo = values(get("albedo"), n, tw, "albedo"), pt.temperature = values(get("temperature"), n, tw, "temperature");
        targets.push_back(pt);
      }
    }
    sbv::check_particles(name, kind, g, ps);
    const int mesh = b_.add_particles(name, kind, g, ps, nullptr, targets);
    json node = {{"name", name}, {"mesh", mesh}};
    auto arg = [&](const char* k) { return d.contains(k) ? py::object(d[k]) : py::object(py::none()); };
    place(node, arg("translation"), arg("rotation"), arg("scale"), arg("matrix"), where);
    if (d.contains("weights") && !d.contains("keyframes")) {
      const std::vector<float> w = flat(d["weights"], where, "weights");
      if (!targets.empty() && w.size() != targets.size() && w.size() % targets.size() == 0 && d.contains("times"))
        times = flat(d["times"], where, "times"), weights = w;  // animated weights: one row per time
      else if (w.size() == targets.size())
        node["weights"] = std::vector<double>(w.begin(), w.end());
      else
        throw sbv::Error({where, "weights"}, "expected one weight per target (" + std::to_string(targets.size()) + "), or one row per time with times=");
    }
    if (!targets.empty() && !d.contains("weights")) node["weights"] = std::vector<double>(targets.size(), 0.0);
    const int n = b_.add_node(node);
    if (!times.empty() && !targets.empty()) b_.add_channel(name, n, "weights", times, weights);
    return n;
  }

  int add_mesh(const std::string& name, const py::object& positions, const py::object& indices, const py::object& normals,
               const py::object& color, const py::object& translation, const py::object& rotation, const py::object& scale,
               const py::object& matrix) {
    const std::string where = "mesh " + name;
    std::vector<uint32_t> idx;
    if (!indices.is_none()) {
      const auto a = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(indices);
      if (!a) throw sbv::Error({where, "indices"}, "expected an integer array");
      for (py::ssize_t i = 0; i < a.size(); ++i) {
        if (a.data()[i] < 0 || a.data()[i] > 0xFFFFFFFFll) throw sbv::Error({where, "indices"}, "index " + std::to_string(a.data()[i]) + " is not a vertex");
        idx.push_back(uint32_t(a.data()[i]));
      }
    }
    const std::vector<float> c = flat(color, where, "color");
    if (c.size() != 3) throw sbv::Error({where, "color"}, "expected linear RGB, three numbers");
    const int mat = b_.add_material(name, vec3(c[0], c[1], c[2]));
    const int mesh = b_.add_mesh(name, flat(positions, where, "positions"), idx, flat(normals, where, "normals"), mat);
    json node = {{"name", name}, {"mesh", mesh}};
    place(node, translation, rotation, scale, matrix, where);
    return b_.add_node(node);
  }

  int add_camera(const std::string& name, const py::object& eye, const py::object& target, const py::object& up,
                 const py::object& matrix, double yfov, const py::object& aspect, double znear, const py::object& zfar) {
    const std::string where = "camera " + name;
    if (!(yfov > 0 && yfov < 3.14159)) throw sbv::Error({where, "yfov"}, "expected a vertical field of view in (0, pi) radians");
    if (!(znear > 0)) throw sbv::Error({where, "znear"}, "expected znear > 0");
    const double far = zfar.is_none() ? 0.0 : zfar.cast<double>();
    if (!zfar.is_none() && !(far > znear)) throw sbv::Error({where, "zfar"}, "expected zfar > znear");
    const int cam = b_.add_camera(name, yfov, aspect.is_none() ? 0.0 : aspect.cast<double>(), znear, far);
    json node = {{"name", name}, {"camera", cam}};
    if (!eye.is_none()) {
      if (!matrix.is_none()) throw sbv::Error({where, "matrix"}, "give eye/target or matrix, not both");
      const std::vector<vec3> e = points(eye, where, "eye"), t = points(target, where, "target"), u = points(up, where, "up");
      if (e.size() != 1 || t.size() != 1 || u.size() != 1) throw sbv::Error({where, "target"}, "expected eye, target and up as three numbers each");
      if (glm::length(t[0] - e[0]) == 0) throw sbv::Error({where, "target"}, "is the eye: expected a point to look at");
      node["translation"] = {e[0].x, e[0].y, e[0].z};
      node["rotation"] = sbv::look_at_rotation(e[0], t[0], u[0]);
    } else {
      place(node, py::none(), py::none(), py::none(), matrix, where);
    }
    return b_.add_node(node);
  }

  int add_light(const std::string& name, const std::string& type, const py::object& direction, const py::object& position,
                const py::object& color, double intensity, double range) {
    const std::string where = "light " + name;
    const std::vector<float> c = flat(color, where, "color");
    if (c.size() != 3) throw sbv::Error({where, "color"}, "expected linear RGB, three numbers");
    const int light = b_.add_light(name, type, vec3(c[0], c[1], c[2]), intensity, range);
    json node = {{"name", name}, {"extensions", {{"KHR_lights_punctual", {{"light", light}}}}}};
    if (!direction.is_none()) {
      const std::vector<vec3> d = points(direction, where, "direction");
      if (d.size() != 1 || glm::length(d[0]) == 0) throw sbv::Error({where, "direction"}, "expected a non-zero direction (x, y, z)");
      const sbv::quat q = sbv::rotation_onto(vec3(0, 0, -1), glm::normalize(d[0]));
      node["rotation"] = {q.x, q.y, q.z, q.w};
    }
    if (!position.is_none()) {
      const std::vector<vec3> p = points(position, where, "position");
      if (p.size() != 1) throw sbv::Error({where, "position"}, "expected (x, y, z)");
      node["translation"] = {p[0].x, p[0].y, p[0].z};
    }
    return b_.add_node(node);
  }

  void animate(int node, const py::object& times, const py::object& translation, const py::object& rotation, const py::object& scale,
               const std::string& interpolation, const std::string& name) {
    if (node < 0 || size_t(node) >= b_.doc["nodes"].size()) throw sbv::Error({"animation " + name, "node"}, "expected a node this builder returned");
    const std::vector<float> t = flat(times, "animation " + name, "times");
    if (!translation.is_none()) b_.add_channel(name, node, "translation", t, flat(translation, "animation " + name, "translation"), interpolation);
    if (!rotation.is_none()) b_.add_channel(name, node, "rotation", t, flat(rotation, "animation " + name, "rotation"), interpolation);
    if (!scale.is_none()) b_.add_channel(name, node, "scale", t, flat(scale, "animation " + name, "scale"), interpolation);
  }

  void write(const py::object& path) { b_.write(py::str(path).cast<std::string>()); }

 private:
  static json new_doc() { return {{"asset", {{"version", "2.0"}}}, {"scene", 0}, {"scenes", {{{"nodes", json::array()}}}}}; }
  GltfBuilder b_;
};

}  // namespace

void bind_scene_builder(py::module_& m) {
  py::class_<PyBuilder>(m, "SceneBuilder",
                        "A scene from arrays, written as glTF (.gltf, one file) or GLB with SBV_particles (docs/your-own-scene.md)")
      .def(py::init<const py::object&>(), py::arg("base") = py::none(),
           "base: a .gltf/.glb whose meshes, cameras, lights and animations the scene starts from")
      .def("add_particles", &PyBuilder::add_particles, py::arg("name") = "particles", py::arg("kind") = "smoke", py::arg("g") = 0.0,
           "A particle system: positions (N, 3), radius, density (tau per unit length), optional albedo, temperature (fire), "
           "color (N, 3, written as COLOR_0); targets=[{positions/radius/density/...: deltas}] with weights=, or "
           "keyframes=[{positions: ..., ...}] with times= (base and each keyframe); translation/rotation/scale/matrix place its node. "
           "Returns the node index.")
      .def("add_mesh", &PyBuilder::add_mesh, py::arg("name"), py::arg("positions"), py::arg("indices") = py::none(),
           py::arg("normals") = py::none(), py::arg("color") = std::vector<double>{0.8, 0.8, 0.8}, py::arg("translation") = py::none(),
           py::arg("rotation") = py::none(), py::arg("scale") = py::none(), py::arg("matrix") = py::none(),
           "An opaque triangle mesh: positions (V, 3), indices (T, 3) or None, normals (V, 3), base colour. Returns the node index.")
      .def("add_camera", &PyBuilder::add_camera, py::arg("name") = "camera", py::arg("eye") = py::none(), py::arg("target") = py::none(),
           py::arg("up") = std::vector<double>{0, 1, 0}, py::arg("matrix") = py::none(), py::arg("yfov") = 0.8,
           py::arg("aspect") = py::none(), py::arg("znear") = 0.1, py::arg("zfar") = py::none(),
           "A perspective camera looking from eye at target (or placed by a 4x4 world matrix). Returns the node index.")
      .def("add_light", &PyBuilder::add_light, py::arg("name") = "light", py::arg("type") = "directional", py::arg("direction") = py::none(),
           py::arg("position") = py::none(), py::arg("color") = std::vector<double>{1, 1, 1}, py::arg("intensity") = 1.0,
           py::arg("range") = 0.0, "A KHR_lights_punctual light: directional (shining along direction), point or spot. Returns the node index.")
      .def("animate", &PyBuilder::animate, py::arg("node"), py::arg("times"), py::arg("translation") = py::none(),
           py::arg("rotation") = py::none(), py::arg("scale") = py::none(), py::arg("interpolation") = "LINEAR",
           py::arg("name") = "animation", "Keyframes of a node's translation (K, 3), rotation (K, 4: x, y, z, w) or scale (K, 3)")
      .def("write", &PyBuilder::write, py::arg("path"), "Writes the scene atomically: .glb as GLB, else .gltf");
}
