#include <sbv/shade/shade.h>

#include <sbv/shade/detail.h>

#include <sbv/scene/animation.h>
#include <sbv/shade/cie1931.h>

#include <algorithm>

namespace sbv {

PhaseTable make_phase_table(double g, int n) {
  PhaseTable t;
  t.g = g;
  t.v.resize(size_t(std::max(2, n)));
  for (size_t i = 0; i < t.v.size(); ++i) t.v[i] = float(phase_cornette_shanks(-1.0 + 2.0 * double(i) / double(t.v.size() - 1), g));
  return t;
}

double planck(double lambda, double T) {
  constexpr double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23;
  if (!(T > 0)) return 0.0;
  const double a = h * c / (lambda * k * T);
  return 2.0 * h * c * c / (std::pow(lambda, 5) * std::expm1(a));
}

namespace {
// Planck against the table: the CIE's summation at the table's 5 nm step.
vec3 blackbody_xyz_raw(double T) {
  vec3 xyz(0.0);
  for (int i = 0; i < kCie1931Count; ++i) {
    const double b = planck((kCie1931First + kCie1931Step * i) * 1e-9, T);
    xyz += vec3(kCie1931[i][0], kCie1931[i][1], kCie1931[i][2]) * b;
  }
  return xyz;
}
}  // namespace

vec3 blackbody_xyz(double T) {
  if (!(T > 0)) return vec3(0.0);
  static const double norm = 1.0 / blackbody_xyz_raw(1800.0).y;  // Y(1800 K) = 1
  return blackbody_xyz_raw(T) * norm;
}

vec3 blackbody_rgb(double T) {
  const vec3 xyz = blackbody_xyz(T);
  // XYZ -> linear sRGB (D65), IEC 61966-2-1; out-of-gamut negatives clamped.
  const vec3 rgb(3.2404542 * xyz.x - 1.5371385 * xyz.y - 0.4985314 * xyz.z,
                 -0.9692660 * xyz.x + 1.8760108 * xyz.y + 0.0415560 * xyz.z,
                 0.0556434 * xyz.x - 0.2040259 * xyz.y + 1.0572252 * xyz.z);
  return glm::max(rgb, vec3(0.0));
}

Lighting scene_lighting(const Scene& scene, double t) {
  Lighting L;
  L.light_dir = glm::normalize(vec3(-0.3, -1.0, -0.2));
  std::vector<mat4> world;
  for (const auto& l : scene.lights) {
    if (l.type != LightType::directional || l.node < 0) continue;
    if (world.empty()) world = world_from_nodes(scene, t);
    L.light_dir = glm::normalize(transform_vector(world[l.node], vec3(0.0, 0.0, -1.0)));
    L.light_radiance = l.color * l.intensity;
    break;
  }
  return L;
}

vec3 shade_surface(const Lighting& light, const vec3& base, vec3 n, const vec3& view_dir) {
  const double len = glm::length(n);
  if (!(len > 0)) return base * light.ambient;
  n /= len;
  if (glm::dot(n, view_dir) > 0) n = -n;  // face the viewer
  const double lambert = std::max(0.0, -glm::dot(n, light.light_dir));
  return base * (light.ambient + light.light_radiance * lambert);
}

namespace {
double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

// Texel index of an integer-valued texel coordinate, wrapped (REPEAT) or
// clamped to the edge; always in [0, n), for any double (not finite: 0).
// fmod of a tiny negative number plus n rounds to n, hence the final clamp.
int wrap(double x, int n, bool repeat) {
  if (!std::isfinite(x)) return 0;
  if (repeat) {
    x = std::fmod(x, double(n));
    if (x < 0) x += n;
  }
  return int(std::clamp(x, 0.0, double(n - 1)));
}

vec4 texel(const Texture& t, int x, int y) {
  const uint8_t* p = &t.rgba[(size_t(y) * size_t(t.width) + size_t(x)) * 4];
  return vec4(p[0], p[1], p[2], p[3]) / 255.0;
}
}  // namespace

vec3 material_base_color(const Scene& scene, int material, const vec2& uv0, const vec2& uv1) {
  if (material < 0) return vec3(1.0);
  const Material& m = scene.materials[material];
  vec3 base(m.base_color);
  if (m.base_color_texture < 0) return base;
  const Texture& tex = scene.textures[m.base_color_texture];
  if (tex.width == 0) return base;
  vec2 uv = m.texcoord == 1 ? uv1 : uv0;
  const TextureTransform& tt = m.uv_transform;
  const double c = std::cos(tt.rotation), s = std::sin(tt.rotation);
  uv = vec2(uv.x * tt.scale.x, uv.y * tt.scale.y);
  uv = vec2(c * uv.x + s * uv.y, -s * uv.x + c * uv.y) + tt.offset;  // KHR_texture_transform
  // Texel centres at half-integers, like pixel centres.
  double x = uv.x * tex.width - 0.5, y = uv.y * tex.height - 0.5;
  // Texture coordinates the file or the transform made infinite or NaN
  // sample texel 0 rather than index memory.
  if (!std::isfinite(x)) x = 0.0;
  if (!std::isfinite(y)) y = 0.0;
  vec4 sample;
  if (tex.nearest) {
    const int ix = wrap(std::floor(x + 0.5), tex.width, tex.repeat_s);
    const int iy = wrap(std::floor(y + 0.5), tex.height, tex.repeat_t);
    sample = texel(tex, ix, iy);
  } else {
    const double fx = std::floor(x), fy = std::floor(y);
    const double ax = x - fx, ay = y - fy;
    const int x0 = wrap(fx, tex.width, tex.repeat_s), x1 = wrap(fx + 1, tex.width, tex.repeat_s);
    const int y0 = wrap(fy, tex.height, tex.repeat_t), y1 = wrap(fy + 1, tex.height, tex.repeat_t);
    sample = (texel(tex, x0, y0) * (1 - ax) + texel(tex, x1, y0) * ax) * (1 - ay) +
             (texel(tex, x0, y1) * (1 - ax) + texel(tex, x1, y1) * ax) * ay;
  }
  return base * vec3(srgb_to_linear(sample.x), srgb_to_linear(sample.y), srgb_to_linear(sample.z));
}

vec3 particle_emission(const Lighting& light, ParticleKind kind, double kelvin) {
  return kind == ParticleKind::fire ? light.emission_scale * blackbody_rgb(kelvin) : vec3(0.0);
}

vec3 particle_source(const Lighting& light, double albedo, double g, const vec3& emission, const vec3& view_dir) {
  return particle_source_from_phase(light, albedo, phase_cornette_shanks(phase_cosine(light, view_dir), g), emission);
}

const BlackBodyTable& blackbody_table() {
  static const BlackBodyTable table = [] {
    BlackBodyTable t;
    t.rgb.resize(2001);
    for (size_t k = 0; k < t.rgb.size(); ++k) t.rgb[k] = vec3f(blackbody_rgb(double(k) * BlackBodyTable::kStep));
    return t;
  }();
  return table;
}

}  // namespace sbv
