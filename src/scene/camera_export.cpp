#include <sbv/scene/camera_export.h>

#include <sbv/scene/animation.h>

#include <cstring>

namespace sbv {

namespace {

mat4 perspective(const View& v, double zz, double zw) {
  mat4 p(0.0);
  p[0][0] = 1.0 / v.tan_half_x;
  p[1][1] = 1.0 / v.tan_half_y;
  p[2][2] = zz;
  p[3][2] = zw;
  p[2][3] = -1.0;
  return p;
}

nlohmann::json rows(const mat4& m) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) r.push_back({m[0][i], m[1][i], m[2][i], m[3][i]});
  return r;
}

int flat_id(const Scene& scene, int system, int index) {
  int off = 0;
  for (int s = 0; s < system; ++s) off += int(scene.particles[size_t(s)].positions.size());
  return off + index;
}

}  // namespace

mat4 projection_gl(const View& v) {
  const double n = v.znear, f = v.zfar;
  if (std::isinf(f)) return perspective(v, -1.0, -2.0 * n);
  return perspective(v, (f + n) / (n - f), 2.0 * f * n / (n - f));
}

mat4 projection_zo(const View& v) {
  const double n = v.znear, f = v.zfar;
  if (std::isinf(f)) return perspective(v, -1.0, -n);
  return perspective(v, f / (n - f), f * n / (n - f));
}

mat4 projection_reversed(const View& v) {
  const double n = v.znear, f = v.zfar;
  if (std::isinf(f)) return perspective(v, 0.0, n);
  return perspective(v, n / (f - n), f * n / (f - n));
}

nlohmann::json camera_json(const Scene& scene, int camera, double t, int width, int height) {
  const View v = make_view(scene, camera, t, width, height);
  const Camera& c = scene.cameras[size_t(camera)];
  return {{"camera", c.name},
          {"synthesized_default", c.node < 0},
          {"time", t},
          {"size", {width, height}},
          {"world_to_camera", rows(v.camera_from_world)},
          {"camera_to_world", rows(v.world_from_camera)},
          {"projection", {{"gl", rows(projection_gl(v))}, {"zero_to_one", rows(projection_zo(v))}, {"reversed_z", rows(projection_reversed(v))}}},
          {"yfov", v.yfov},
          {"xfov", 2.0 * std::atan(v.tan_half_x)},
          {"aspect", double(width) / double(height)},
          {"near", v.znear},
          {"far", std::isinf(v.zfar) ? nlohmann::json(nullptr) : nlohmann::json(v.zfar)},
          {"conventions",
           "matrices are rows of column-vector transforms (p' = M p); camera space looks down -Z with +Y up (glTF), right-handed; "
           "pixel (i, j), row 0 at the top, is sampled by one ray through raster (i + 0.5, j + 0.5): NDC x = 2 (i + 0.5) / W - 1, "
           "y = 1 - 2 (j + 0.5) / H; distance is Euclidean along that ray from the eye"}};
}

nlohmann::json particles_json(const Scene& scene, int camera, double t, int width, int height) {
  const View v = make_view(scene, camera, t, width, height);
  nlohmann::json out = nlohmann::json::array();
  for (const ViewParticle& p : view_particles(scene, scene_pose(scene, t), v, nullptr))
    out.push_back({{"p", {p.p.x, p.p.y, p.p.z}}, {"radius", p.r}, {"tau", p.tau}, {"albedo", p.albedo}, {"g", p.g},
                   {"kelvin", p.kelvin}, {"kind", to_string(p.kind)}, {"id", flat_id(scene, p.system, p.index)}});
  return out;
}

std::string particles_blob(const Scene& scene, int camera, double t, int width, int height) {
  const View v = make_view(scene, camera, t, width, height);
  const std::vector<ViewParticle> ps = view_particles(scene, scene_pose(scene, t), v, nullptr);
  std::string b = "SBVP";
  auto put32 = [&](uint32_t x) {
    for (int k = 0; k < 4; ++k) b += char((x >> (8 * k)) & 0xFF);
  };
  auto putf = [&](double x) {
    const float f = float(x);
    uint32_t u;
    std::memcpy(&u, &f, 4);
    put32(u);
  };
  put32(1);
  put32(uint32_t(ps.size()));
  for (const ViewParticle& p : ps) {
    for (double x : {p.p.x, p.p.y, p.p.z, p.r, p.tau, p.albedo, p.g, p.kelvin}) putf(x);
    put32(uint32_t(p.kind));
    put32(uint32_t(flat_id(scene, p.system, p.index)));
  }
  return b;
}

}  // namespace sbv
