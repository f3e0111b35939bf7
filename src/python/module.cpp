// `import sbv`: the library from Python (docs/api.md).
// Scenes load as sbv.Scene; reference() and render() return sbv.Image,
// whose pixels numpy reads in place (np.asarray(image), image["A"]);
// check() and validate() return their results.json as dicts, with the
// verdict of their gates. Options have the command line's names and
// values (particle_scale= for --particle-scale) and are checked by the
// same library code, so errors are sbv.Error with the same location text.
#include <sbv/sbv.h>
#include <sbv/util/json_read.h>
#ifdef SBV_HAVE_GL
#include <sbv/gl/gl_renderer.h>
#endif

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <string>
#include <vector>

namespace py = pybind11;

namespace {

// ---- results: JSON to Python objects --------------------------------------

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const nlohmann::json& e : j) l.append(to_python(e));
      return std::move(l);
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_python(it.value());
      return std::move(d);
    }
    default: return py::none();  // binary and discarded values: never in results
  }
}

// A list as a float64 array (copied): (N,) for numbers, (N, 3) for points.
py::array_t<double> array_of(const std::vector<double>& v) {
  py::array_t<double> a(py::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
py::array_t<double> array_of(const std::vector<sbv::vec3>& v) {
  py::array_t<double> a({py::ssize_t(v.size()), py::ssize_t(3)});
  double* d = a.mutable_data();
  for (size_t i = 0; i < v.size(); ++i) d[3 * i] = v[i].x, d[3 * i + 1] = v[i].y, d[3 * i + 2] = v[i].z;
  return a;
}

// Scene.particle_systems: each system's values as the loader read them.
py::list particle_systems(const sbv::Scene& s) {
  static const char* kinds[] = {"smoke", "dust", "fire"};
  py::list out;
  for (const sbv::ParticleSystem& ps : s.particles) {
    py::dict d;
    d["name"] = ps.name, d["kind"] = kinds[int(ps.kind)], d["g"] = ps.g;
    d["node"] = ps.node < 0 ? std::string() : s.nodes[size_t(ps.node)].name;
    d["positions"] = array_of(ps.positions), d["radius"] = array_of(ps.radius), d["density"] = array_of(ps.density);
    d["albedo"] = array_of(ps.albedo), d["temperature"] = array_of(ps.temperature);
    py::list targets;
    for (const sbv::ParticleMorphTarget& t : ps.targets) {
      py::dict td;
      td["positions"] = array_of(t.position), td["radius"] = array_of(t.radius), td["density"] = array_of(t.density);
      td["albedo"] = array_of(t.albedo), td["temperature"] = array_of(t.temperature);
      targets.append(td);
    }
    d["targets"] = targets;
    out.append(d);
  }
  return out;
}

// ---- arguments ------------------------------------------------------------

// A camera given as None (the first), an index or a name.
int camera_index(const sbv::Scene& scene, const py::object& camera) {
  if (camera.is_none()) return sbv::find_camera(scene, "");
  if (py::isinstance<py::int_>(camera)) return sbv::find_camera(scene, std::to_string(camera.cast<long long>()));
  return sbv::find_camera(scene, camera.cast<std::string>());
}

struct Size {
  int width = 0, height = 0;
};

// None: 512 rows, the width from the camera's aspect ratio (as --size).
Size image_size(const sbv::Scene& scene, int camera, const py::object& size) {
  Size s;
  if (size.is_none()) {
    sbv::default_image_size(scene.cameras[size_t(camera)], 512, &s.width, &s.height);
    return s;
  }
  const auto wh = size.cast<std::pair<int, int>>();
  if (wh.first < 1 || wh.second < 1 || wh.first > 65536 || wh.second > 65536)
    throw sbv::Error({"", "size"}, "expected width and height in 1..65536, got " + std::to_string(wh.first) + "x" +
                                         std::to_string(wh.second));
  return {wh.first, wh.second};
}

std::vector<double> frame_times(const py::object& times, double time) {
  if (times.is_none()) {
    sbv::check_time(time, "time");
    return {time};
  }
  sbv::check_time(time, "time");
  std::vector<double> t = times.cast<std::vector<double>>();
  if (t.empty()) throw sbv::Error({"", "times"}, "expected at least one time");
  sbv::check_times(t.data(), t.size(), "times");
  return t;
}

sbv::ThresholdsFile thresholds_file(const py::object& path, const sbv::GateCatalog& catalog) {
  return path.is_none() ? sbv::ThresholdsFile{} : sbv::load_thresholds(path.cast<std::string>(), catalog);
}

// ---- images ---------------------------------------------------------------

// The layout of `img`'s pixels: (height, width, channels) float32.
py::buffer_info buffer_of(const sbv::ChannelImage& img) {
  const py::ssize_t c = py::ssize_t(img.names.size()), f = sizeof(float);
  return py::buffer_info(const_cast<float*>(img.data.data()), f, py::format_descriptor<float>::format(), 3,
                         {py::ssize_t(img.height), py::ssize_t(img.width), c}, {py::ssize_t(img.width) * c * f, c * f, f});
}

// The pixels of `img` as a float32 array that shares its memory, kept
// alive by `owner` (the Python object holding img).
py::array pixels(const sbv::ChannelImage& img, py::handle owner) {
  const py::buffer_info b = buffer_of(img);
  return py::array_t<float>(b.shape, b.strides, img.data.data(), owner);
}

// One channel: the first two axes of the pixels, offset to the channel.
py::array channel_view(const sbv::ChannelImage& img, const std::string& name, py::handle owner) {
  const int ch = img.channel(name);
  if (ch < 0) throw py::key_error("no channel \"" + name + "\" in this image");
  const py::buffer_info b = buffer_of(img);
  return py::array_t<float>({b.shape[0], b.shape[1]}, {b.strides[0], b.strides[1]}, img.data.data() + ch, owner);
}

// An image from an (H, W, C) array and C channel names (copied).
sbv::ChannelImage image_from_array(py::array_t<float, py::array::c_style | py::array::forcecast> a, std::vector<std::string> names) {
  if (a.ndim() != 3 || a.shape(2) != py::ssize_t(names.size()))
    throw py::value_error("expected an array of shape (height, width, " + std::to_string(names.size()) + ") for channels " +
                          py::str(py::cast(names)).cast<std::string>());
  sbv::ChannelImage img;
  img.height = int(a.shape(0));
  img.width = int(a.shape(1));
  img.names = std::move(names);
  img.data.assign(a.data(), a.data() + a.size());
  return img;
}

// One candidate in memory: an sbv.Image, or a dict of (height, width)
// arrays by channel name ({"A": a, "distance": d}).
sbv::ChannelImage candidate_image(const py::handle& h, size_t index) {
  if (py::isinstance<sbv::ChannelImage>(h)) return h.cast<sbv::ChannelImage>();
  if (!py::isinstance<py::dict>(h))
    throw py::type_error("candidate " + std::to_string(index) + ": expected a file name, an sbv.Image or a dict of (height, width) arrays");
  sbv::ChannelImage img;
  std::vector<py::array_t<float, py::array::c_style | py::array::forcecast>> planes;
  for (const auto& [k, v] : h.cast<py::dict>()) {
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(v);
    const std::string name = py::str(k).cast<std::string>();
    if (!a || a.ndim() != 2) throw py::value_error("candidate " + std::to_string(index) + ": channel " + name + " is not a (height, width) array");
    if (planes.empty()) {
      img.height = int(a.shape(0));
      img.width = int(a.shape(1));
    } else if (a.shape(0) != img.height || a.shape(1) != img.width) {
      throw py::value_error("candidate " + std::to_string(index) + ": channel " + name + " is " + std::to_string(a.shape(0)) + "x" +
                            std::to_string(a.shape(1)) + ", the first was " + std::to_string(img.height) + "x" + std::to_string(img.width));
    }
    img.names.push_back(name);
    planes.push_back(a);
  }
  if (planes.empty()) throw py::value_error("candidate " + std::to_string(index) + ": no channels");
  img.data.resize(size_t(img.width) * size_t(img.height) * planes.size());
  for (size_t c = 0; c < planes.size(); ++c) {
    const float* p = planes[c].data();
    for (size_t i = 0; i < size_t(img.width) * size_t(img.height); ++i) img.data[i * planes.size() + c] = p[i];
  }
  return img;
}

// A dict (or any JSON-able Python value) as JSON, through Python's json.
nlohmann::json from_python(const py::handle& obj) {
  const std::string text = py::module_::import("json").attr("dumps")(obj).cast<std::string>();
  return nlohmann::json::parse(text);
}

// A results.json given as a dict, a file name or an output folder.
nlohmann::json results_of(const py::object& r) {
  if (py::isinstance<py::dict>(r)) return from_python(r);
  std::string path = r.cast<std::string>();
  if (std::filesystem::is_directory(path)) path += "/results.json";
  return sbv::read_json_file(path);
}

// ---- the commands ---------------------------------------------------------

// Runs `f` with the GIL released (sbv's threads never touch Python).
template <typename F>
auto without_gil(F&& f) {
  py::gil_scoped_release unlocked;
  return f();
}

sbv::ChannelImage reference(const sbv::Scene& scene, const py::object& camera, double time, const py::object& size, int spp,
                            const std::string& density) {
  sbv::ReferenceOptions opt;
  opt.density = sbv::density_model(density);
  opt.spp = sbv::checked_spp(spp);
  const int cam = camera_index(scene, camera);
  const Size s = image_size(scene, cam, size);
  sbv::check_time(time, "time");
  sbv::check_memory(double(s.width) * double(s.height) * sbv::kReferenceBytesPerPixel, 0.0, {"", "size"},
                    "the reference at " + std::to_string(s.width) + "x" + std::to_string(s.height));
  py::gil_scoped_release unlocked;
  return sbv::render_reference(scene, cam, time, s.width, s.height, opt, nullptr);
}

sbv::ChannelImage render(const sbv::Scene& scene, const sbv::SplatSettings& settings, const py::object& camera, double time,
                         const py::object& size, const std::string& backend) {
  const sbv::SplatOptions opt = sbv::splat_options(settings);
  if (backend != "cpu" && backend != "gl") throw sbv::Error({"", "backend"}, "expected cpu or gl, got \"" + backend + "\"");
#ifndef SBV_HAVE_GL
  if (backend == "gl")
    throw sbv::Error({"", "backend"}, "this sbv was built without the OpenGL backend (libepoxy-dev, libegl-dev and libgl-dev were not found)");
#endif
  const int cam = camera_index(scene, camera);
  const Size s = image_size(scene, cam, size);
  sbv::check_time(time, "time");
  sbv::check_memory(double(s.width) * double(s.height) * sbv::kRenderBytesPerPixel, 0.0, {"", "size"},
                    "rendering at " + std::to_string(s.width) + "x" + std::to_string(s.height));
  py::gil_scoped_release unlocked;
#ifdef SBV_HAVE_GL
  if (backend == "gl") {
    // A context per call: the renderer keeps a scene's meshes while the
    // same Scene is drawn, which a context shared across calls could not
    // tell from a new Scene at the same address.
    sbv::check_gl_support(opt);
    sbv::GlRenderer gl;
    return gl.render(scene, cam, time, s.width, s.height, opt, nullptr);
  }
#endif
  return sbv::render_splat(scene, cam, time, s.width, s.height, opt, nullptr);
}

// A run's results.json as a dict, with the verdict of its gates.
py::dict with_verdict(nlohmann::json results, const sbv::ThresholdsFile& thresholds) {
  sbv::add_verdict(results, thresholds);
  results["sbv_version"] = sbv::sbv_version();
  return to_python(results);
}

py::dict check(const sbv::Scene& scene, const py::object& candidates, const py::object& times, const py::object& camera, int spp,
               const std::string& density, bool radiance, bool flip_y, const std::string& depth,
               const std::map<std::string, std::string>& channels, const py::object& thresholds, bool images, bool diagnose) {
  sbv::CheckOptions co;
  co.diagnose = diagnose;
  const sbv::ThresholdsFile t =
      thresholds.is_none() ? sbv::default_check_thresholds(radiance) : thresholds_file(thresholds, sbv::check_gate_catalog());
  co.fraction = sbv::fraction_requests(t);
  co.radiance = radiance;
  co.spp = sbv::checked_spp(spp);
  co.density = sbv::density_model(density);
  co.conventions.flip_y = flip_y;
  co.conventions.depth = sbv::depth_convention(depth);
  co.conventions.channels = channels;
  // A file name, an image or a dict of arrays; or a list of them, one per time.
  const bool one = py::isinstance<py::str>(candidates) || py::isinstance<sbv::ChannelImage>(candidates) || py::isinstance<py::dict>(candidates);
  std::vector<py::object> items;
  if (one) {
    items.push_back(candidates);
  } else {
    for (const auto& c : candidates) items.push_back(py::reinterpret_borrow<py::object>(c));
  }
  const bool files = !items.empty() && py::isinstance<py::str>(items.front());
  for (size_t i = 0; i < items.size(); ++i) {
    if (files != py::isinstance<py::str>(items[i])) throw py::type_error("candidates: all file names or all images, not a mix");
    if (files)
      co.files.push_back(items[i].cast<std::string>());
    else
      co.images.push_back(candidate_image(items[i], i));
  }
  co.times = frame_times(times, 0.0);
  co.thresholds = t;
  co.camera = camera_index(scene, camera);
  sbv::CheckOutput r = without_gil([&] { return sbv::run_check(scene, co); });
  r.results["sbv_version"] = sbv::sbv_version();
  py::dict d = to_python(r.results);
  if (images) {
    py::dict im;
    im["reference"] = py::cast(std::move(r.reference));
    im["candidate"] = py::cast(std::move(r.candidate));
    im["error"] = py::cast(std::move(r.error));
    d["images"] = im;
  }
  return d;
}

py::dict validate(const sbv::Scene& scene, const py::object& methods, const py::object& metrics, const py::object& times,
                  const py::object& camera, const py::object& size, const std::string& density, const sbv::SplatSettings& settings,
                  const py::object& thresholds, bool images) {
  const sbv::ThresholdsFile t = thresholds_file(thresholds, sbv::validate_gate_catalog());
  sbv::ValidateOptions vo;
  vo.fraction = sbv::fraction_requests(t);
  vo.base = sbv::splat_options(settings);
  if (!methods.is_none()) vo.methods = sbv::splat_methods_named(methods.cast<std::vector<std::string>>());
  if (vo.methods.empty())
    for (const sbv::SplatMethodInfo& m : sbv::splat_methods()) vo.methods.push_back(&m);
  if (!metrics.is_none()) vo.metrics = sbv::metric_groups_named(metrics.cast<std::vector<std::string>>());
  vo.density = sbv::density_model(density);
  vo.camera = camera_index(scene, camera);
  const Size s = image_size(scene, vo.camera, size);
  vo.width = s.width;
  vo.height = s.height;
  vo.times = frame_times(times, 0.0);
  sbv::check_memory(double(s.width) * double(s.height) * sbv::kValidateBytesPerPixelMethod * double(vo.methods.size()) +
                        sbv::kResultsBytesPerFrameMethod * double(vo.times.size() * vo.methods.size()),
                    0.0, {"", "size"},
                    "validating " + std::to_string(vo.methods.size()) + " methods at " + std::to_string(s.width) + "x" +
                        std::to_string(s.height) + " over " + std::to_string(vo.times.size()) + " frame(s)");
  sbv::ValidateOutput vr = without_gil([&] { return sbv::run_validation(scene, vo); });
  py::dict d = with_verdict(std::move(vr.results), t);
  if (images) {
    py::dict im;
    im["reference"] = py::cast(std::move(vr.reference));
    for (auto& [name, mi] : vr.images) {
      py::dict one;
      one["render"] = py::cast(std::move(mi.render));
      one["error"] = py::cast(std::move(mi.error));
      im[py::str(name)] = one;
    }
    d["images"] = im;
  }
  return d;
}

// The rows of a table as {name: help}.
template <typename Rows>
py::dict table(const Rows& rows) {
  py::dict d;
  for (const auto& r : rows) d[py::str(r.name)] = py::str(r.help);
  return d;
}

// ---- errors ---------------------------------------------------------------

// sbv.Error(ValueError): str() is the command line's message ("file:
// pointer: what"); .file, .pointer and .detail are its parts, .kind is
// "input", "size" or "output".
PyObject* g_error_type = nullptr;

void raise_error(const sbv::Error& e) {
  static const char* kinds[] = {"input", "size", "output"};
  py::object err = py::reinterpret_borrow<py::object>(g_error_type)(e.what());
  err.attr("file") = e.where().file;
  err.attr("pointer") = e.where().path;
  err.attr("detail") = e.detail();
  err.attr("kind") = kinds[int(e.kind())];
  PyErr_SetObject(g_error_type, err.ptr());
}

}  // namespace

void bind_scene_builder(py::module_& m);  // scene_builder.cpp

PYBIND11_MODULE(sbv, m) {
  m.doc() = "sbv: exact references and validation for particle-splatting renderers (docs/api.md)";
  // PEP 440: the version and, as its local label, the commit ("0.1.0+g1a2b3c4d5e6f").
  {
    const std::string id = sbv::sbv_build_id();
    m.attr("__version__") = id.substr(0, id.find(' '));
  }

  g_error_type = PyErr_NewExceptionWithDoc("sbv.Error", "An sbv error: str() is 'file: pointer: what'; .file, .pointer, .detail, .kind",
                                           PyExc_ValueError, nullptr);
  m.attr("Error") = py::handle(g_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const sbv::Error& e) {
      raise_error(e);
    }
  });

  bind_scene_builder(m);

  py::class_<sbv::ChannelImage>(m, "Image", py::buffer_protocol(),
                                "A float image with named channels; np.asarray(image) is (height, width, channels) float32, shared")
      .def(py::init(&image_from_array), py::arg("array"), py::arg("channels"), "An image from an (H, W, C) array and C channel names")
      .def_readonly("width", &sbv::ChannelImage::width)
      .def_readonly("height", &sbv::ChannelImage::height)
      .def_readonly("channels", &sbv::ChannelImage::names)
      .def_property_readonly("array", [](py::object self) { return pixels(self.cast<const sbv::ChannelImage&>(), self); },
                             "(height, width, channels) float32, sharing the image's memory")
      .def("__getitem__", [](py::object self, const std::string& name) {
        return channel_view(self.cast<const sbv::ChannelImage&>(), name, self);
      }, "One channel as a (height, width) view")
      .def("__contains__", [](const sbv::ChannelImage& img, const std::string& name) { return img.channel(name) >= 0; })
      .def("__repr__", [](const sbv::ChannelImage& img) {
        std::string n;
        for (const std::string& c : img.names) n += (n.empty() ? "" : ", ") + c;
        return "<sbv.Image " + std::to_string(img.width) + "x" + std::to_string(img.height) + " [" + n + "]>";
      })
      .def_buffer(&buffer_of);

  py::class_<sbv::Scene>(m, "Scene", "A glTF scene as sbv reads it (sbv.load)")
      .def_readonly("path", &sbv::Scene::path)
      .def_property_readonly("cameras", [](const sbv::Scene& s) {
        std::vector<std::string> names;
        for (const sbv::Camera& c : s.cameras) names.push_back(c.name);
        return names;
      })
      .def_readonly("warnings", &sbv::Scene::warnings)
      .def_readonly("ignored", &sbv::Scene::ignored)
      .def_property_readonly("particle_systems", &particle_systems,
                             "Each system as loaded (object space): name, kind, g, node, positions (N, 3), radius, density, "
                             "albedo, temperature (float64 arrays; temperature empty unless given) and targets (their deltas)")
      .def("info", [](const sbv::Scene& s) { return to_python(sbv::scene_info(s)); }, "What `sbv info --json` prints")
      .def("__repr__", [](const sbv::Scene& s) { return "<sbv.Scene " + s.path + ">"; });

  m.def("load", [](const std::string& path, bool allow_outside_uris) {
    sbv::LoadLimits limits;
    limits.allow_outside_uris = allow_outside_uris;
    py::gil_scoped_release unlocked;
    return sbv::load_gltf(path, limits);
  }, py::arg("path"), py::arg("allow_outside_uris") = false, "Loads a glTF 2.0 scene (.gltf or .glb) as `sbv info` reads it");

  m.def("reference", &reference, py::arg("scene"), py::kw_only(), py::arg("camera") = py::none(), py::arg("time") = 0.0,
        py::arg("size") = py::none(), py::arg("spp") = 1, py::arg("density") = "article",
        "The exact reference (`sbv reference`): channels R G B A transmittance tau distance and the blend's");

  m.def("render", [](const sbv::Scene& scene, const std::string& method, const py::object& camera, double time, const py::object& size,
                     int particle_scale, const std::string& upsample, const std::string& distance_storage,
                     const std::string& target_storage, double fade, const std::string& layers, const std::string& backend) {
    return render(scene, {method, particle_scale, upsample, distance_storage, target_storage, fade, layers}, camera, time, size, backend);
  }, py::arg("scene"), py::kw_only(), py::arg("method") = "spherical", py::arg("camera") = py::none(), py::arg("time") = 0.0,
        py::arg("size") = py::none(), py::arg("particle_scale") = 1, py::arg("upsample") = "bilinear",
        py::arg("distance_storage") = "float32", py::arg("target_storage") = "float", py::arg("fade") = 0.25,
        py::arg("layers") = "joint", py::arg("backend") = "cpu",
        "The splatting renderer (`sbv render`): backend 'cpu', or 'gl' (OpenGL 4.3 through EGL) where sbv.has_gl");
#ifdef SBV_HAVE_GL
  m.attr("has_gl") = true;
#else
  m.attr("has_gl") = false;
#endif

  m.def("check", &check, py::arg("scene"), py::arg("candidates"), py::kw_only(), py::arg("times") = py::none(),
        py::arg("camera") = py::none(), py::arg("spp") = 1, py::arg("density") = "article", py::arg("radiance") = false,
        py::arg("flip_y") = false, py::arg("depth") = "euclidean", py::arg("channels") = std::map<std::string, std::string>{},
        py::arg("thresholds") = py::none(), py::arg("images") = false, py::arg("diagnose") = true,
        "Another renderer's output against the exact reference (`sbv check`): candidates are EXR file names, sbv.Images or dicts "
        "of (height, width) arrays by channel (A, transmittance, tau, distance, R, G, B), one or a list with one per time; "
        "results.json as a dict, with gates, pass and, when a gate fails, diagnoses");

  m.def("validate", [](const sbv::Scene& scene, const py::object& methods, const py::object& metrics, const py::object& times,
                       const py::object& camera, const py::object& size, const std::string& density, int particle_scale,
                       const std::string& upsample, const std::string& distance_storage, const std::string& target_storage,
                       double fade, const std::string& layers, const py::object& thresholds, bool images) {
    return validate(scene, methods, metrics, times, camera, size, density,
                    {"spherical", particle_scale, upsample, distance_storage, target_storage, fade, layers}, thresholds, images);
  }, py::arg("scene"), py::kw_only(), py::arg("methods") = py::none(), py::arg("metrics") = py::none(),
        py::arg("times") = py::none(), py::arg("camera") = py::none(), py::arg("size") = py::none(), py::arg("density") = "article",
        py::arg("particle_scale") = 1, py::arg("upsample") = "bilinear", py::arg("distance_storage") = "float32",
        py::arg("target_storage") = "float", py::arg("fade") = 0.25, py::arg("layers") = "joint",
        py::arg("thresholds") = py::none(), py::arg("images") = false,
        "The validator (`sbv validate`): results.json as a dict, with gates and pass");

  m.def("read_image", [](const std::string& path) {
    py::gil_scoped_release unlocked;
    return sbv::read_image(path);
  }, py::arg("path"), "Reads an EXR (or any image OpenImageIO reads) with its channel names");
  m.def("write_exr", [](const std::string& path, const sbv::ChannelImage& img) {
    py::gil_scoped_release unlocked;
    sbv::write_exr(path, img);
  }, py::arg("path"), py::arg("image"), "Writes a float EXR, atomically");

  m.def("camera", [](const sbv::Scene& scene, const py::object& camera, double time, const py::object& size) {
    const int cam = camera_index(scene, camera);
    const Size sz = image_size(scene, cam, size);
    sbv::check_time(time, "time");
    return to_python(sbv::camera_json(scene, cam, time, sz.width, sz.height));
  }, py::arg("scene"), py::kw_only(), py::arg("camera") = py::none(), py::arg("time") = 0.0, py::arg("size") = py::none(),
        "The view exactly as sbv renders it (`sbv camera --json`): matrices, projections, rays");

  m.def("merge", [](const std::vector<std::string>& shards, const py::object& thresholds) {
    std::vector<sbv::ShardFile> files;
    for (const std::string& p : shards) files.push_back(sbv::read_shard(std::filesystem::is_directory(p) ? p + "/results.json" : p));
    nlohmann::json merged = sbv::merge_shards(files);
    return with_verdict(std::move(merged), thresholds_file(thresholds, sbv::validate_gate_catalog()));
  }, py::arg("shards"), py::kw_only(), py::arg("thresholds") = py::none(),
        "The results of `sbv validate --shard K/N` runs (their results.json or folders) joined into one run's (`sbv merge`), gated");

  m.def("baseline", [](const py::object& results, const std::string& margin, const std::string& date, const py::object& previous) {
    const nlohmann::json prev = previous.is_none() ? nlohmann::json(nullptr)
                                : py::isinstance<py::dict>(previous) ? from_python(previous)
                                                                      : sbv::read_json_file(previous.cast<std::string>());
    // The reasons' date: today's (UTC), as `sbv baseline` writes it, unless given.
    const std::string day = !date.empty() ? date
                            : py::module_::import("datetime").attr("datetime").attr("now")(py::module_::import("datetime").attr("timezone").attr("utc"))
                                  .attr("strftime")("%Y-%m-%d").cast<std::string>();
    return to_python(sbv::make_baseline(results_of(results), sbv::parse_margin(margin), day, prev));
  }, py::arg("results"), py::kw_only(), py::arg("margin") = "rel=0.1,abs=1e-7,ulps=16", py::arg("date") = "", py::arg("previous") = py::none(),
        "Thresholds from a run (`sbv baseline`): results as a dict, results.json or output folder; previous thresholds are updated; "
        "date (YYYY-MM-DD) goes into the reasons, today's by default");

  m.def("diff", [](const py::object& a, const py::object& b, const std::string& margin) {
    return to_python(sbv::diff_results(results_of(a), results_of(b), sbv::parse_margin(margin)));
  }, py::arg("a"), py::arg("b"), py::kw_only(), py::arg("margin") = "rel=0.1,abs=1e-7,ulps=16",
        "Two runs compared (`sbv diff A B`): each headline value's change, regressions flagged");

  m.def("data_dir", &sbv::data_dir, "The folder of sbv's bundled scenes and schemas (share/sbv when installed)");
  m.def("bundled_scene", &sbv::bundled_scene, py::arg("name"), "A bundled scene's .gltf by name ('duck-smoke')");
  m.def("bundled_thresholds", &sbv::bundled_thresholds, py::arg("name"), "A bundled scene's thresholds.json");
  m.attr("build_id") = sbv::sbv_build_id();

  m.def("image_module_path", &sbv::image_module_path, "The OpenImageIO module sbv loaded for images ('' before the first)");

  m.attr("methods") = table(sbv::splat_methods());
  m.attr("metric_groups") = table(sbv::metric_groups());
  m.attr("density_models") = table(sbv::density_models());
}
