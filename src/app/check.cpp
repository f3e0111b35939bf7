#include <sbv/app/check.h>

#include <sbv/io/image_io.h>
#include <sbv/metrics/metrics.h>
#include <sbv/trace/reference.h>
#include <sbv/util/error.h>
#include <sbv/util/table.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace sbv {

const char* const kContractChannels[7] = {"A", "transmittance", "tau", "distance", "R", "G", "B"};

const std::vector<DepthConvention>& depth_conventions() {
  static const std::vector<DepthConvention> kDepth = {
      {"euclidean", "distance from the eye along the pixel-centre ray (sbv's own)", [](double v, double, double) { return v; }, true},
      {"view-z", "view depth: distance from the eye plane, positive in front",
       [](double v, double, double) { return v; }, false},
      {"ndc-gl", "OpenGL NDC z in [-1, 1] (-1 at near; a [0, 1] depth buffer d is 2d - 1)",
       [](double z, double n, double f) {
         if (z >= 1.0) return inf;
         return std::isinf(f) ? 2.0 * n / (1.0 - z) : 2.0 * f * n / ((f + n) - z * (f - n));
       },
       false},
      {"ndc-zo", "zero-to-one depth (D3D, Vulkan, glClipControl): 0 at near, 1 at far",
       [](double d, double n, double f) {
         if (d >= 1.0) return inf;
         return std::isinf(f) ? n / (1.0 - d) : f * n / (f - d * (f - n));
       },
       false},
      {"ndc-zo-reversed", "reversed-Z zero-to-one depth: 1 at near, 0 at far (or infinity)",
       [](double d, double n, double f) {
         if (d <= 0.0) return inf;
         return std::isinf(f) ? n / d : f * n / (n + d * (f - n));
       },
       false},
  };
  return kDepth;
}

const DepthConvention* find_depth_convention(const std::string& name) { return find_row(depth_conventions(), name); }

std::string depth_convention_names() { return row_names(depth_conventions()); }

const DepthConvention* depth_convention(const std::string& name) {
  if (const DepthConvention* d = find_depth_convention(name)) return d;
  throw Error({"", "depth"}, "expected " + depth_convention_names() + "; got \"" + name + "\"");
}

std::string candidate_file(const std::string& pattern, int index) {
  const size_t pc = pattern.find('%');
  if (pc == std::string::npos) return pattern;
  size_t i = pc + 1;
  bool zero = false;
  if (i < pattern.size() && pattern[i] == '0') {
    zero = true;
    ++i;
  }
  int width = 0;
  while (i < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[i])) && width < 100) width = width * 10 + (pattern[i++] - '0');
  if (i >= pattern.size() || pattern[i] != 'd' || pattern.find('%', i + 1) != std::string::npos)
    throw Error({"", "candidate"}, "expected one integer conversion such as %04d in \"" + pattern + "\"");
  std::string num = std::to_string(index);
  if (int(num.size()) < width) num = std::string(size_t(width) - num.size(), zero ? '0' : ' ') + num;
  return pattern.substr(0, pc) + num + pattern.substr(i + 1);
}

Candidate adapt_candidate(const ChannelImage& in, const std::string& file, const CandidateConventions& conv, const View& view) {
  // Which file channel each contract channel comes from.
  std::map<std::string, std::string> source;
  for (const char* c : kContractChannels)
    if (in.channel(c) >= 0) source[c] = c;
  for (const auto& [contract, name] : conv.channels) {
    const std::string& wanted = contract;  // a lambda cannot capture a structured binding before C++20
    if (std::find_if(std::begin(kContractChannels), std::end(kContractChannels), [&](const char* c) { return wanted == c; }) ==
        std::end(kContractChannels))
      throw Error({"", "channel"}, "\"" + contract + "\" is not a channel sbv checks; expected A, transmittance, tau, distance, R, G or B");
    if (in.channel(name) < 0) {
      std::string have;
      for (const std::string& n : in.names) have += (have.empty() ? "" : ", ") + n;
      throw Error({file, "channels"}, "no channel \"" + name + "\" for " + contract + "; the file has " + have);
    }
    source[contract] = name;
  }
  // A channel that looks like alpha but is not named A is refused rather
  // than read past (the check would fall back on transmittance, or find
  // no alpha at all, and say nothing).
  if (!source.count("A") && !conv.channels.count("A"))
    for (const std::string& n : in.names) {
      std::string last = n.substr(n.find_last_of('.') == std::string::npos ? 0 : n.find_last_of('.') + 1);
      for (char& c : last) c = char(std::tolower(static_cast<unsigned char>(c)));
      if (last == "alpha" || last == "a") {
        std::string have;
        for (const std::string& h : in.names) have += (have.empty() ? "" : ", ") + h;
        throw Error({file, "channels"}, "the channel \"" + n + "\" looks like alpha, but sbv reads alpha from \"A\": map it with --channel A=" + n +
                                            " (the file has " + have + ")");
      }
    }
  Candidate out;
  ChannelImage& img = out.image;
  img.width = in.width;
  img.height = in.height;
  for (const char* c : kContractChannels)
    if (source.count(c)) img.names.push_back(c);
  for (const std::string& n : in.names) {
    bool used = false;
    for (const auto& [contract, name] : source) used |= name == n;
    if (!used) out.ignored.push_back(n);
  }
  const size_t nch = img.names.size();
  img.data.assign(size_t(in.width) * size_t(in.height) * nch, 0.0f);
  const DepthConvention* depth = conv.depth ? conv.depth : &depth_conventions()[0];
  for (size_t k = 0; k < nch; ++k) {
    const int src = in.channel(source[img.names[k]]);
    const bool is_distance = img.names[k] == "distance";
    for (int y = 0; y < in.height; ++y) {
      const int sy = conv.flip_y ? in.height - 1 - y : y;
      for (int x = 0; x < in.width; ++x) {
        double v = in.at(x, sy, src);
        if (is_distance && !depth->is_distance) {
          const double tx = (2.0 * (x + 0.5) / in.width - 1.0) * view.tan_half_x;
          const double ty = (1.0 - 2.0 * (y + 0.5) / in.height) * view.tan_half_y;
          v = depth->view_depth(v, view.znear, view.zfar) * std::sqrt(1.0 + tx * tx + ty * ty);
        }
        img.at(x, y, int(k)) = float(v);
      }
    }
  }
  return out;
}

std::string check_candidate_name(const CheckOptions& opt, size_t i) {
  if (i < opt.files.size()) return opt.files[i];
  return "candidate " + std::to_string(i);
}

ChannelImage check_candidate(const CheckOptions& opt, size_t i) {
  const size_t n = opt.images.empty() ? opt.files.size() : opt.images.size();
  if (n != opt.times.size())
    throw Error({"", "candidate"}, "expected one candidate per time: " + std::to_string(n) + " candidates, " + std::to_string(opt.times.size()) +
                                       " times");
  if (!opt.images.empty()) {
    const ChannelImage& img = opt.images[i];
    if (img.width <= 0 || img.height <= 0 || img.data.size() != size_t(img.width) * size_t(img.height) * img.names.size())
      throw Error({check_candidate_name(opt, i), "size"}, "an in-memory candidate needs width x height x channels values");
    return img;
  }
  return read_image(opt.files[i]);
}

CheckOutput run_check(const Scene& scene, const CheckOptions& opt) {
  CheckOutput out;
  nlohmann::json& res = out.results;
  const Camera& cam = scene.cameras[size_t(opt.camera)];
  res["schema"] = "sbv-results/1";
  res["scene"] = scene.path;
  res["camera"] = cam.name;
  res["times"] = opt.times;
  res["density"] = opt.density->name;
  res["particle_scale"] = 1;
  res["candidates"] = nlohmann::json::array();
  for (size_t i = 0; i < opt.times.size(); ++i) res["candidates"].push_back(check_candidate_name(opt, i));
  nlohmann::json frames = nlohmann::json::array();
  ChannelImage prev_cand, prev_ref;
  double pop = 0;
  nlohmann::json pop_where = nullptr;
  int width = 0, height = 0;
  std::vector<std::string> ignored;
  ChannelImage first_raw;  // the first frame as read, for the diagnoses
  for (size_t fi = 0; fi < opt.times.size(); ++fi) {
    const std::string file = check_candidate_name(opt, fi);
    const ChannelImage raw = check_candidate(opt, fi);
    if (fi == 0 && opt.diagnose) first_raw = raw;
    if (fi == 0) {
      width = raw.width;
      height = raw.height;
      if (cam.aspect > 0 && std::abs(double(width) / height - cam.aspect) > 0.01 * cam.aspect)
        throw Error({file, "size"}, std::to_string(width) + "x" + std::to_string(height) + " does not have the aspect ratio of camera '" +
                                        cam.name + "' (" + std::to_string(cam.aspect) + ")",
                    ErrorKind::size);
    } else if (raw.width != width || raw.height != height) {
      throw Error({file, "size"}, std::to_string(raw.width) + "x" + std::to_string(raw.height) + " differs from the first frame's " +
                                      std::to_string(width) + "x" + std::to_string(height),
                  ErrorKind::size);
    }
    const View view = make_view(scene, opt.camera, opt.times[fi], width, height);
    Candidate cand = adapt_candidate(raw, file, opt.conventions, view);
    if (fi == 0) {
      ignored = cand.ignored;
      if (!opt.radiance)
        for (const char* c : {"R", "G", "B"})
          if (cand.image.channel(c) >= 0) ignored.push_back(std::string(c) + " (radiance: --radiance)");
    }
    ChannelImage ref = check_reference(scene, opt, opt.times[fi], width, height);
    nlohmann::json fj = {{"time", opt.times[fi]}, {"file", file}, {"pixel", candidate_metrics(cand.image, ref, file, opt.radiance, opt.fraction)}};
    if (opt.radiance && cand.image.channel("R") >= 0 && cand.image.channel("G") >= 0 && cand.image.channel("B") >= 0) {
      // ꟻLIP of the radiance (opt-in: it depends on sbv's shading).
      Plane<float> hdr;
      fj["flip"] = flip_metrics(rgb_plane(ref), rgb_plane(cand.image), pixels_per_degree(opt.flip_viewing), &hdr);
      if (fi == 0) out.flip = std::move(hdr);
    }
    // A from transmittance, for clipping, popping and the error image.
    if (cand.image.channel("A") < 0) cand.image = with_alpha_and_transmittance(cand.image, file);
    // Clipping as validate scores it (metric group clipping): alpha jumps
    // where a surface cuts a particle's chord, beyond the reference's. The
    // cut mask is of pixel-centre rays, so only with one sample a pixel.
    if (opt.spp == 1) {
      const Plane<float> distance = channel_plane(ref, "distance");
      const Worst c = clipping_score(cand.image, ref, surface_cut_mask(exact_pairs(scene, view, opt.times[fi], distance), distance));
      fj["clipping"] = {{"score", c.score}, {"pixel", {c.at.x, c.at.y}}};
    }
    frames.push_back(fj);
    if (fi > 0) {
      const Worst p = popping_score(prev_cand, cand.image, prev_ref, ref);
      if (pop_where.is_null() || p.score > pop) {
        pop = p.score;
        pop_where = {{"time", opt.times[fi]}, {"pixel", {p.at.x, p.at.y}}};
      }
    }
    if (fi == 0) {
      out.error = error_image(cand.image, ref);
      out.candidate = cand.image;
      out.reference = ref;
    }
    prev_cand = std::move(cand.image);
    prev_ref = std::move(ref);
  }
  res["size"] = {width, height};
  res["ignored_channels"] = ignored;
  res["metrics"] = {"pixel"};
  if (opt.spp == 1) res["metrics"].push_back("clipping");
  if (opt.times.size() > 1) res["metrics"].push_back("popping");
  if (opt.radiance) res["metrics"].push_back("flip");
  nlohmann::json cj = {{"frames", frames}};
  if (opt.times.size() > 1) cj["popping"] = {{"score", pop}, {"where", pop_where}};
  res["results"] = {{"candidate", cj}};
  nlohmann::json channels = nlohmann::json::object();
  for (const auto& [k, v] : opt.conventions.channels) channels[k] = v;
  res["options"] = {{"size", {width, height}}, {"camera", cam.name}, {"times", opt.times}, {"density", opt.density->name},
                    {"spp", opt.spp}, {"depth", opt.conventions.depth ? opt.conventions.depth->name : "euclidean"},
                    {"flip_y", opt.conventions.flip_y}, {"radiance", opt.radiance}, {"channels", channels}};
  const ThresholdsFile thresholds = opt.thresholds ? *opt.thresholds : default_check_thresholds(opt.radiance);
  out.passed = add_verdict(res, thresholds).failed == 0;
  if (!out.passed && opt.diagnose) res["diagnoses"] = diagnose_check(scene, opt, out.reference, thresholds, &first_raw);
  return out;
}

ChannelImage check_reference(const Scene& scene, const CheckOptions& opt, double t, int width, int height, int half_pixels) {
  ReferenceOptions ro;
  ro.blend = false;  // a candidate is compared with the exact integral only
  ro.density = opt.density;
  ro.spp = opt.spp;
  if (half_pixels == 0) return render_reference(scene, opt.camera, t, width, height, ro, nullptr);
  // Pixel x' of a (W+1)-wide view with tan_half_x' = tan_half_x (W+1)/W
  // looks along (2 (x' + 0.5)/(W+1) - 1) tan_half_x' = (2 x'/W - 1)
  // tan_half_x: this view's raster point x = x'; the same in y. The image
  // aspect keeps tan_half_x' = (W+1)/(H+1) tan_half_y' (make_view).
  if (opt.camera < 0 || opt.camera >= int(scene.cameras.size())) throw Error({scene.path, "/cameras"}, "no camera " + std::to_string(opt.camera));
  Scene wide = scene;
  Camera& cam = wide.cameras[size_t(opt.camera)];
  cam.yfov = 2.0 * std::atan(std::tan(0.5 * cam.yfov) * double(height + 1) / height);
  const ChannelImage big = render_reference(wide, opt.camera, t, width + 1, height + 1, ro, nullptr);
  const int o = half_pixels < 0 ? 0 : 1;
  ChannelImage out;
  out.width = width;
  out.height = height;
  out.names = big.names;
  const size_t nch = big.names.size();
  out.data.resize(size_t(width) * size_t(height) * nch);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (size_t c = 0; c < nch; ++c) out.at(x, y, int(c)) = big.at(x + o, y + o, int(c));
  return out;
}

// The defaults (docs/checking-a-renderer.md): tight enough that the
// exact reference passes and the same image shifted by one pixel fails;
// radiance only with --radiance.
ThresholdsFile default_check_thresholds(bool radiance) {
  ThresholdsFile t;
  auto add = [&](const char* metric, double bound, const char* reason, bool optional) {
    Threshold th;
    th.metric = metric;
    th.bound = bound;
    th.reason = reason;
    th.optional = optional;  // a channel the candidate may not have
    th.pointer = "default";
    t.thresholds.push_back(th);
  };
  add("pixel.alpha.max", 1e-3, "default: alpha within 1e-3 of the exact reference everywhere", false);
  add("pixel.transmittance.max", 1e-3, "default: transmittance within 1e-3 everywhere", false);
  add("pixel.tau.rmse", 1e-3, "default: optical depth RMSE within 1e-3 (when the candidate has tau)", true);
  add("pixel.distance_rel.max", 1e-4, "default: distance map within 1e-4 relative (when the candidate has distance)", true);
  if (radiance) add("pixel.radiance.rmse", 1e-3, "default: radiance RMSE within 1e-3 (--radiance)", false);
  return t;
}

}  // namespace sbv
