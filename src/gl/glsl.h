// The GLSL of the OpenGL backend's passes (gl_renderer.h). The particle
// pass's fragment shader is kParticleFragmentHead, the prelude of method.h,
// the method's own `glsl` and kParticleFragmentMain, in that order.
//
// Rows: GL's window rows run bottom-up; every shader names an sbv row
// (top-down) where it reads or writes one, converting with
// y_sbv = height - 1 - y_gl.
#pragma once

namespace sbv::glsl {

inline constexpr const char* kVersion = "#version 430 core\n";

// A triangle covering the viewport, from gl_VertexID alone.
inline constexpr const char* kFullscreenVertex = R"glsl(
void main() {
  vec2 p = vec2((gl_VertexID & 1) * 4 - 1, (gl_VertexID >> 1) * 4 - 1);
  gl_Position = vec4(p, 0.0, 1.0);
}
)glsl";

// Pass 1: meshes in camera space (the model-view matrix per instance),
// projected with the reversed-Z infinite perspective: clip z = znear,
// w = view depth, so depth = znear / view depth (clip control zero-to-one).
inline constexpr const char* kOpaqueVertex = R"glsl(
layout(location = 0) in vec3 a_position;
uniform mat4 u_model_view;
uniform vec2 u_focal;  // 1 / tan(half fov), x and y
uniform float u_znear;
void main() {
  vec4 c = u_model_view * vec4(a_position, 1.0);
  gl_Position = vec4(c.x * u_focal.x, c.y * u_focal.y, u_znear, -c.z);
}
)glsl";

// The visibility buffer: instance + 1 (0: no surface) and triangle.
inline constexpr const char* kOpaqueFragment = R"glsl(
uniform uint u_instance;
layout(location = 0) out uvec2 o_id;
void main() { o_id = uvec2(u_instance + 1u, uint(gl_PrimitiveID)); }
)glsl";

// The distance map from the depth buffer: view depth znear / depth times
// the pixel ray's secant; +inf where nothing was drawn.
inline constexpr const char* kDistanceFragment = R"glsl(
uniform sampler2D u_depth;
uniform vec2 u_tan_half;
uniform vec2 u_size;
uniform float u_znear;
layout(location = 0) out float o_distance;
void main() {
  float z = texelFetch(u_depth, ivec2(gl_FragCoord.xy), 0).r;
  float sx = (2.0 * gl_FragCoord.x / u_size.x - 1.0) * u_tan_half.x;
  float sy = (2.0 * gl_FragCoord.y / u_size.y - 1.0) * u_tan_half.y;
  o_distance = z > 0.0 ? (u_znear / z) * sqrt(1.0 + sx * sx + sy * sy) : uintBitsToFloat(0x7f800000u);
}
)glsl";

// The distance map at the particle target: per texel the nearest surface
// over the output pixels it covers (sbv rows: texel y covers rows
// y s .. (y + 1) s - 1, clipped to the image).
inline constexpr const char* kTargetDistanceFragment = R"glsl(
uniform sampler2D u_distance;
uniform int u_scale;
uniform ivec2 u_out;     // output size
uniform ivec2 u_target;  // target size
layout(location = 0) out float o_distance;
void main() {
  ivec2 g = ivec2(gl_FragCoord.xy);
  int ty = u_target.y - 1 - g.y;
  float m = uintBitsToFloat(0x7f800000u);
  for (int yy = ty * u_scale; yy < min(u_out.y, (ty + 1) * u_scale); ++yy)
    for (int xx = g.x * u_scale; xx < min(u_out.x, (g.x + 1) * u_scale); ++xx)
      m = min(m, texelFetch(u_distance, ivec2(xx, u_out.y - 1 - yy), 0).r);
  o_distance = m;
}
)glsl";

// Pass 2: one instance per particle, a 4-vertex strip. Quads parallel to
// the image plane of half-size r through the centre (u_quad 0) or at the
// sphere's far view depth (1), or the silhouette's pixel box (2, sbv rows).
inline constexpr const char* kParticleVertex = R"glsl(
layout(location = 0) in vec4 a_centre_r;   // camera space, radius
layout(location = 1) in vec4 a_medium;     // tau, 1 / r, phase table row
layout(location = 2) in vec3 a_scatter;
layout(location = 3) in vec3 a_base;
layout(location = 4) in vec4 a_box;        // x0 y0 x1 y1, target pixels, sbv rows
layout(location = 5) in vec4 a_detail_at;  // detail offset u, v, start time; temperature T0
layout(location = 6) in vec4 a_detail_tex; // its atlas: first row, width, height, frames
layout(location = 7) in vec4 a_detail_read;  // fps, scale, amplitude, t1
layout(location = 8) in vec4 a_detail_fire;  // has a detail texture, is fire, (1 - albedo) emission scale
layout(location = 9) in vec3 a_ambient;      // albedo x ambient (fire's source with detail)
uniform int u_quad;
uniform vec2 u_focal;
uniform float u_znear;
uniform vec2 u_target;
flat out vec4 v_centre_r;
flat out vec4 v_medium;
flat out vec3 v_scatter;
flat out vec3 v_base;
flat out vec4 v_detail_at, v_detail_tex, v_detail_read, v_detail_fire;
flat out vec3 v_ambient;
void main() {
  v_detail_at = a_detail_at;
  v_detail_tex = a_detail_tex;
  v_detail_read = a_detail_read;
  v_detail_fire = a_detail_fire;
  v_ambient = a_ambient;
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
  v_centre_r = a_centre_r;
  v_medium = a_medium;
  v_scatter = a_scatter;
  v_base = a_base;
  if (u_quad == 2) {
    vec2 px = vec2(corner.x < 0.0 ? a_box.x : a_box.z, corner.y < 0.0 ? a_box.w : a_box.y);
    gl_Position = vec4(2.0 * px.x / u_target.x - 1.0, 1.0 - 2.0 * px.y / u_target.y, 0.5, 1.0);
  } else {
    vec3 c = a_centre_r.xyz;
    if (u_quad == 1) c.z -= a_centre_r.w;
    vec3 q = c + vec3(corner * a_centre_r.w, 0.0);
    gl_Position = vec4(q.x * u_focal.x, q.y * u_focal.y, u_znear, -q.z);
  }
}
)glsl";

inline constexpr const char* kParticleFragmentHead = R"glsl(
flat in vec4 v_centre_r;
flat in vec4 v_medium;
flat in vec3 v_scatter;
flat in vec3 v_base;
flat in vec4 v_detail_at, v_detail_tex, v_detail_read, v_detail_fire;
flat in vec3 v_ambient;
uniform sampler2D u_detail;     // every detail atlas of the scene, stacked, R32F
uniform sampler2D u_blackbody;  // BlackBodyTable: 2001 x 1, RGB at 10 K steps
uniform float u_time;
uniform sampler2D u_target_distance;
uniform sampler2D u_phase;  // 256 x tables, R32F
uniform vec2 u_tan_half;
uniform vec2 u_target;
uniform float u_znear;
uniform float u_fade;
uniform vec3 u_light;  // the light's travel direction, camera space
layout(location = 0) out vec4 o_colour;  // alpha S, alpha: blended L (1 - a) + a S, T (1 - a)
layout(location = 1) out vec4 o_sums;    // tau, hit, fragment: added
)glsl";

// The phase table read as PhaseTable::lookup reads it (linear between
// entries), then the fragment: a fragment outside the method's footprint
// blends alpha 0 and still counts, as the CPU renderer's does.
inline constexpr const char* kParticleFragmentMain = R"glsl(
float phase_of(float c, int row) {
  float x = (clamp(c, -1.0, 1.0) + 1.0) * 0.5 * 255.0;
  int i = min(int(x), 254);
  float f = x - float(i);
  float v0 = texelFetch(u_phase, ivec2(i, row), 0).r, v1 = texelFetch(u_phase, ivec2(i + 1, row), 0).r;
  return v0 + (v1 - v0) * f;
}
// shade/detail.h's detail_value in float: the particle's square of its
// animated texture at the billboard point, bilinear in a frame, linear
// between frames, wrapping (the article's volume texture).
int wrap(float i, int n) {
  float m = i - float(n) * trunc(i / float(n));
  return int(m < 0.0 ? m + float(n) : m) % n;
}
float detail_texel(int f, int x, int y) {
  int W = int(v_detail_tex.y);
  return texelFetch(u_detail, ivec2(f * W + x, int(v_detail_tex.x) + y), 0).r;
}
// One frame, bilinear between four texels (detail_value's `frame`).
float detail_frame(int f, int x0, int y0, int x1, int y1, float ax, float ay) {
  float a = detail_texel(f, x0, y0), b1 = detail_texel(f, x1, y0), c = detail_texel(f, x0, y1), d = detail_texel(f, x1, y1);
  float top = a + (b1 - a) * ax, bottom = c + (d - c) * ax;
  return top + (bottom - top) * ay;
}
float detail_value(float sx, float sy) {
  int W = int(v_detail_tex.y), H = int(v_detail_tex.z), F = int(v_detail_tex.w);
  float inv_r = v_medium.y;
  vec3 P = v_centre_r.xyz;
  float bx = (-P.z * sx - P.x) * inv_r, by = (-P.z * sy - P.y) * inv_r;
  float scale = v_detail_read.y;
  float u = v_detail_at.x + scale * (0.5 + 0.5 * bx);
  float v = v_detail_at.y + scale * (0.5 - 0.5 * by);
  float fx = u * float(W) - 0.5, fy = v * float(H) - 0.5, ff = (v_detail_at.z + u_time) * v_detail_read.x;
  if (isinf(fx) || isnan(fx) || isinf(fy) || isnan(fy) || isinf(ff) || isnan(ff)) return 0.5;
  float x0f = floor(fx), y0f = floor(fy), f0f = floor(ff);
  float ax = fx - x0f, ay = fy - y0f, af = ff - f0f;
  int x0 = wrap(x0f, W), y0 = wrap(y0f, H), f0 = wrap(f0f, F);
  int x1 = (x0 + 1) % W, y1 = (y0 + 1) % H, f1 = (f0 + 1) % F;
  float v0 = detail_frame(f0, x0, y0, x1, y1, ax, ay), v1 = detail_frame(f1, x0, y0, x1, y1, ax, ay);
  return v0 + (v1 - v0) * af;
}
// BlackBodyTable::lookup.
vec3 blackbody(float kelvin) {
  int n = textureSize(u_blackbody, 0).x;
  float x = clamp(kelvin / 10.0, 0.0, float(n - 1));
  int i = min(int(x), n - 2);
  float f = x - float(i);
  vec3 a = texelFetch(u_blackbody, ivec2(i, 0), 0).rgb, b = texelFetch(u_blackbody, ivec2(i + 1, 0), 0).rgb;
  return a + (b - a) * f;
}
void main() {
  FragmentIn f;
  f.sx = (2.0 * gl_FragCoord.x / u_target.x - 1.0) * u_tan_half.x;
  f.sy = (2.0 * gl_FragCoord.y / u_target.y - 1.0) * u_tan_half.y;
  f.sec = sqrt(1.0 + f.sx * f.sx + f.sy * f.sy);
  f.p = v_centre_r.xyz;
  f.r = v_centre_r.w;
  f.inv_r = v_medium.y;
  f.tau = v_medium.x;
  f.Ds = texelFetch(u_target_distance, ivec2(gl_FragCoord.xy), 0).r;
  f.znear = u_znear;
  f.fade = u_fade;
  vec3 base = v_base;
  if (v_detail_fire.x != 0.0) {
    // The density scaled by the detail value; fire's temperature T0 + T1
    // detail, its colour from the black-body table (shade/detail.h).
    float dv = detail_value(f.sx, f.sy);
    f.tau = v_medium.x * (1.0 + v_detail_read.z * (2.0 * dv - 1.0));
    if (v_detail_fire.y != 0.0) base = v_ambient + v_detail_fire.z * blackbody(v_detail_at.w + v_detail_read.w * dv);
  }
  FragmentOut o = method_fragment(f);
  float a = o.discard_it ? 0.0 : o.alpha;
  float depth = o.discard_it ? 0.0 : o.depth;
  vec3 dir = vec3(f.sx, f.sy, -1.0) / f.sec;
  float phase = phase_of(-dot(u_light, dir), int(v_medium.z));
  o_colour = vec4(a * (v_scatter * phase + base), a);
  o_sums = vec4(depth, a != 0.0 ? 1.0 : 0.0, 1.0, 0.0);
}
)glsl";

// Separate layers: one layer's target, laid over the accumulated target
// by blending (L = L_layer + T_layer L, T = T_layer T; sums added).
inline constexpr const char* kLayerFragment = R"glsl(
uniform sampler2D u_layer_colour;
uniform sampler2D u_layer_sums;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out vec4 o_sums;
void main() {
  o_colour = texelFetch(u_layer_colour, ivec2(gl_FragCoord.xy), 0);
  o_sums = texelFetch(u_layer_sums, ivec2(gl_FragCoord.xy), 0);
}
)glsl";

// Pass 3: the target over the opaque colour at each output pixel, with the
// CPU renderer's taps: u = (x + 0.5) / s - 0.5, clamped at the borders.
inline constexpr const char* kComposeFragment = R"glsl(
uniform sampler2D u_colour;   // target: L, T
uniform sampler2D u_sums;     // target: tau, hits, fragments
uniform sampler2D u_target_distance;
uniform sampler2D u_distance;  // output resolution
uniform sampler2D u_opaque;    // opaque colour, output resolution
uniform int u_scale;
uniform int u_nearest_depth;
uniform ivec2 u_out;
uniform ivec2 u_target;
layout(location = 0) out vec4 o_rgba;
layout(location = 1) out vec4 o_dtth;  // distance tau transmittance hits
layout(location = 2) out vec4 o_frag;  // fragments
ivec2 texel(int x, int y) { return ivec2(x, u_target.y - 1 - y); }  // sbv row y of the target
void main() {
  ivec2 g = ivec2(gl_FragCoord.xy);
  int x = g.x, y = u_out.y - 1 - g.y;
  float d = texelFetch(u_distance, g, 0).r;
  vec3 bg = texelFetch(u_opaque, g, 0).rgb;
  vec3 L;
  float T, tau, hits, frags;
  if (u_scale == 1) {
    vec4 c = texelFetch(u_colour, g, 0), s = texelFetch(u_sums, g, 0);
    L = c.rgb; T = c.a; tau = s.x; hits = s.y; frags = s.z;
  } else {
    float u = (float(x) + 0.5) / float(u_scale) - 0.5, v = (float(y) + 0.5) / float(u_scale) - 0.5;
    int ix = int(floor(u)), iy = int(floor(v));
    float fx = u - float(ix), fy = v - float(iy);
    int x0 = clamp(ix, 0, u_target.x - 1), x1 = clamp(ix + 1, 0, u_target.x - 1), xn = clamp(int(floor(u + 0.5)), 0, u_target.x - 1);
    int y0 = clamp(iy, 0, u_target.y - 1), y1 = clamp(iy + 1, 0, u_target.y - 1), yn = clamp(int(floor(v + 0.5)), 0, u_target.y - 1);
    ivec2 t[4] = ivec2[4](texel(x0, y0), texel(x1, y0), texel(x0, y1), texel(x1, y1));
    float w[4] = float[4]((1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy);
    if (u_nearest_depth != 0) {
      // Nearest-depth upsampling (Cantlay, GPU Gems 3, ch. 23), as the CPU's.
      float worst = 0.0, best = uintBitsToFloat(0x7f800000u);
      int pick = 0;
      for (int k = 0; k < 4; ++k) {
        float dk = texelFetch(u_target_distance, t[k], 0).r;
        float diff = (isinf(d) && isinf(dk)) ? 0.0 : abs(dk - d);
        worst = max(worst, isinf(diff) || isnan(diff) ? uintBitsToFloat(0x7f800000u) : diff);
        if (diff < best) { best = diff; pick = k; }
      }
      if (!(worst <= 0.01 * (isinf(d) ? 0.0 : d))) {
        for (int k = 0; k < 4; ++k) w[k] = 0.0;
        w[pick] = 1.0;
      }
    }
    vec4 c[4], s[4];
    for (int k = 0; k < 4; ++k) { c[k] = texelFetch(u_colour, t[k], 0); s[k] = texelFetch(u_sums, t[k], 0); }
    vec4 cl = w[0] * c[0] + w[1] * c[1] + w[2] * c[2] + w[3] * c[3];
    L = cl.rgb;
    T = cl.a;
    tau = w[0] * s[0].x + w[1] * s[1].x + w[2] * s[2].x + w[3] * s[3].x;
    vec4 sn = texelFetch(u_sums, texel(xn, yn), 0);
    hits = sn.y;
    frags = sn.z;
  }
  o_rgba = vec4(bg * T + L, 1.0 - T);
  o_dtth = vec4(d, tau, T, hits);
  o_frag = vec4(frags, 0.0, 0.0, 0.0);
}
)glsl";

}  // namespace sbv::glsl
