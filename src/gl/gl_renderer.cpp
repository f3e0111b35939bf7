#include <sbv/gl/gl_renderer.h>

#include <sbv/gl/glsl.h>
#include <sbv/scene/animation.h>
#include <sbv/shade/detail.h>
#include <sbv/splat/budget.h>
#include <sbv/splat/frame.h>
#include <sbv/util/error.h>

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstring>
#include <regex>
#include <sstream>

namespace sbv {

GlslError::GlslError(const std::string& program, int line, const std::string& source_line, const std::string& log)
    : std::runtime_error("GLSL of " + program + " does not compile" +
                         (line > 0 ? " (line " + std::to_string(line) + ": " + source_line + ")" : std::string()) + ": " + log),
      line_(line) {}

void check_gl_support(const SplatOptions& opt) {
  for (const BudgetStage& s : budget_stages())
    if (s.made_exact && !s.gl_draws_exact && s.made_exact(opt))
      throw Error({"", "backend"}, std::string("the error budget's exact stages are the CPU renderer's (here: ") + s.label +
                                       "); the OpenGL backend draws the methods as they are");
}

namespace {

// ---- the context -----------------------------------------------------------

Error no_gl(const std::string& what) { return Error({"", "backend"}, "gl: " + what + " (docs/checking-a-renderer.md, Checking a GPU renderer)"); }

struct EglContext {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  GlDevice device;

  EglContext() {
    // libepoxy aborts the process when it cannot load libEGL: look first.
    void* egl = dlopen("libEGL.so.1", RTLD_LAZY | RTLD_LOCAL);
    if (!egl) throw no_gl("no libEGL.so.1 (Debian: libegl1 and a driver, libegl-mesa0)");
    dlclose(egl);
    const bool surfaceless = epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless");
    const bool device_platform = epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device");
    // Surfaceless Mesa first (no X, no GPU needed), then a vendor's device
    // (NVIDIA's headless EGL), then the default display.
    if (surfaceless) display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY && device_platform) {
      EGLDeviceEXT devices[8];
      EGLint n = 0;
      if (eglQueryDevicesEXT(8, devices, &n) && n > 0) display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
    }
    if (display == EGL_NO_DISPLAY) display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor))
      throw no_gl("no EGL display (tried the surfaceless, device and default platforms; EGL error 0x" + hex(eglGetError()) + ")");
    device.egl = std::to_string(major) + "." + std::to_string(minor);
    if (const char* v = eglQueryString(display, EGL_VENDOR)) device.egl += std::string(" ") + v;
    if (!eglBindAPI(EGL_OPENGL_API)) throw no_gl("EGL cannot bind the OpenGL API");
    const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                            EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!epoxy_has_egl_extension(display, "EGL_KHR_no_config_context")) {
      const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint n = 0;
      if (!eglChooseConfig(display, want, &config, 1, &n) || n < 1) throw no_gl("no EGL config for OpenGL");
    }
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, attrs);
    if (context == EGL_NO_CONTEXT) {
      const EGLint e = eglGetError();
      eglTerminate(display);
      throw no_gl("no OpenGL 4.3 core context (EGL error 0x" + hex(e) + ")");
    }
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      const EGLint e = eglGetError();
      eglDestroyContext(display, context);
      eglTerminate(display);
      throw no_gl("cannot make the context current without a surface (EGL error 0x" + hex(e) + ")");
    }
    auto str = [](GLenum e) {
      const GLubyte* s = glGetString(e);
      return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
    };
    device.vendor = str(GL_VENDOR);
    device.renderer = str(GL_RENDERER);
    device.version = str(GL_VERSION);
    if (epoxy_gl_version() < 43) {
      release();
      throw no_gl("OpenGL 4.3 is needed, the context has " + device.version);
    }
    if (epoxy_gl_version() < 45 && !epoxy_has_gl_extension("GL_ARB_clip_control")) {
      release();
      throw no_gl("clip control (OpenGL 4.5 or ARB_clip_control) is needed, " + device.renderer + " has " + device.version);
    }
  }
  ~EglContext() { release(); }
  void release() {
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    eglTerminate(display);
    display = EGL_NO_DISPLAY;
    context = EGL_NO_CONTEXT;
  }
  static std::string hex(EGLint e) {
    std::ostringstream o;
    o << std::hex << e;
    return o.str();
  }
};

// ---- shaders ---------------------------------------------------------------

// The numbered line of a multi-line source.
std::string source_line(const std::string& src, int line) {
  std::istringstream in(src);
  std::string s;
  for (int i = 1; std::getline(in, s); ++i)
    if (i == line) return s;
  return "";
}

// The first line number a driver's log names: Mesa writes "0:12(5): error",
// NVIDIA "0(12) : error".
int log_line(const std::string& log) {
  std::smatch m;
  if (std::regex_search(log, m, std::regex(R"(\d+:(\d+)\(\d+\))")) || std::regex_search(log, m, std::regex(R"(\d+\((\d+)\))")))
    return std::stoi(m[1].str());
  return 0;
}

// A shader's or a program's info log (glGetShaderiv + glGetShaderInfoLog,
// or the program pair), trailing blanks removed.
template <class GetIv, class GetLog>
std::string info_log(GLuint object, GetIv get_iv, GetLog get_log) {
  GLint n = 0;
  get_iv(object, GL_INFO_LOG_LENGTH, &n);
  std::string log(size_t(std::max(n, 1)), '\0');
  get_log(object, n, nullptr, log.data());
  log = log.c_str();
  while (!log.empty() && (log.back() == '\n' || log.back() == ' ')) log.pop_back();
  return log;
}

GLuint compile(const std::string& program, GLenum type, const std::string& src) {
  const GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    const std::string log = info_log(s, glGetShaderiv, glGetShaderInfoLog);
    glDeleteShader(s);
    const int line = log_line(log);
    throw GlslError(program + (type == GL_VERTEX_SHADER ? " (vertex)" : " (fragment)"), line, source_line(src, line), log);
  }
  return s;
}

GLuint link(const std::string& name, const std::string& vertex, const std::string& fragment) {
  const GLuint vs = compile(name, GL_VERTEX_SHADER, vertex);
  GLuint fs = 0;
  try {
    fs = compile(name, GL_FRAGMENT_SHADER, fragment);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  const GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fs);
  glLinkProgram(p);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    const std::string log = info_log(p, glGetProgramiv, glGetProgramInfoLog);
    glDeleteProgram(p);
    throw GlslError(name + " (link)", 0, "", log);
  }
  return p;
}

std::string with_version(const std::string& body) { return std::string(glsl::kVersion) + body; }

// ---- render targets --------------------------------------------------------

// Texture unit 15 is kept for allocation and uploads, so that they never
// rebind a texture a pass has bound to a sampler's unit.
void bind_for_upload(GLuint id) {
  glActiveTexture(GL_TEXTURE15);
  glBindTexture(GL_TEXTURE_2D, id);
}

// The particle target's colour format for --target-storage.
GLenum target_format(const SplatOptions& opt) { return opt.target_8bit ? GL_RGBA8 : opt.target_half ? GL_RGBA16F : GL_RGBA32F; }

struct GlTexture {
  GLuint id = 0;
  int w = 0, h = 0;
  GLenum format = 0;
  ~GlTexture() { clear(); }
  void clear() {
    if (id) glDeleteTextures(1, &id);
    id = 0;
    w = h = 0;
  }
  // (Re)allocates as w x h of `fmt`, nearest filtering, clamped.
  void ensure(int width, int height, GLenum fmt) {
    if (id && w == width && h == height && format == fmt) return;
    clear();
    glGenTextures(1, &id);
    bind_for_upload(id);
    glTexStorage2D(GL_TEXTURE_2D, 1, fmt, width, height);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    w = width;
    h = height;
    format = fmt;
  }
};

struct Framebuffer {
  GLuint id = 0;
  ~Framebuffer() {
    if (id) glDeleteFramebuffers(1, &id);
  }
  // Binds it with these colour attachments (and depth, if any) and checks it.
  void bind(std::initializer_list<const GlTexture*> colour, const GlTexture* depth = nullptr) {
    if (!id) glGenFramebuffers(1, &id);
    glBindFramebuffer(GL_FRAMEBUFFER, id);
    GLenum bufs[4];
    int k = 0;
    for (const GlTexture* t : colour) {
      glFramebufferTexture2D(GL_FRAMEBUFFER, GLenum(GL_COLOR_ATTACHMENT0 + k), GL_TEXTURE_2D, t->id, 0);
      bufs[k] = GLenum(GL_COLOR_ATTACHMENT0 + k);
      ++k;
    }
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth ? depth->id : 0, 0);
    glDrawBuffers(k, bufs);
    const GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) throw std::runtime_error("gl: incomplete framebuffer (status 0x" + EglContext::hex(EGLint(st)) + ")");
  }
};

void bind_texture(GLuint program, const char* name, int unit, const GlTexture& t) {
  glActiveTexture(GLenum(GL_TEXTURE0 + unit));
  glBindTexture(GL_TEXTURE_2D, t.id);
  glUniform1i(glGetUniformLocation(program, name), unit);
}

// Reads attachment k of the bound framebuffer (RGBA float), rows bottom-up.
void read_rgba(int k, int w, int h, std::vector<float>& out) {
  out.resize(size_t(w) * size_t(h) * 4);
  glReadBuffer(GLenum(GL_COLOR_ATTACHMENT0 + k));
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, out.data());
}

void check_gl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) throw std::runtime_error(std::string("gl: error 0x") + EglContext::hex(EGLint(e)) + " in " + where);
}

// One instance of the particle pass: what kParticleVertex reads.
struct ParticleInstance {
  float centre_r[4];
  float medium[4];  // tau, 1 / r, phase row, unused
  float scatter[3];
  float base[3];
  float box[4];
  float detail_at[4];    // u, v, start time, T0
  float detail_tex[4];   // atlas row, width, height, frames
  float detail_read[4];  // fps, scale, amplitude, t1
  float detail_fire[4];  // has detail, fire, (1 - albedo) emission scale, unused
  float ambient[3];      // albedo x ambient
};
static_assert(sizeof(ParticleInstance) == 37 * sizeof(float), "tightly packed");
constexpr int kInstanceAttributes = 10;

}  // namespace

// ---- the renderer ------------------------------------------------------------

struct GlRenderer::Impl {
  EglContext ctx;
  GLuint vao = 0, particle_vao = 0, empty_vao = 0;
  GLuint mesh_vbo = 0, mesh_ibo = 0, particle_vbo = 0;
  GLuint opaque_prog = 0, distance_prog = 0, target_distance_prog = 0, compose_prog = 0;
  std::vector<std::pair<SplatMethod, GLuint>> particle_progs;  // compiled on first use
  // The meshes in one vertex and one index buffer, uploaded every frame
  // (a Scene carries no identity to key a cache on): per mesh its first
  // index and first vertex.
  std::vector<size_t> mesh_first_index, mesh_first_vertex;
  // Targets, kept from frame to frame.
  GlTexture depth, ids, distance, target_distance, opaque_rgb, colour, sums, out_rgba, out_dtth, out_frag, phase;
  GlTexture detail, blackbody;  // the scene's detail atlases stacked; the black-body table
  GlTexture layer_colour, layer_sums;
  Framebuffer layer_fb;
  GLuint layer_prog = 0;
  // With separate layers: the instances grouped by layer, farthest layer
  // first, each in sorted order.
  struct Layer {
    size_t first = 0, count = 0;
  };
  std::vector<Layer> layers;
  std::vector<int> detail_row;  // per Scene::details entry, its first row in `detail`
  Framebuffer opaque_fb, distance_fb, target_distance_fb, particle_fb, compose_fb;
  GLuint samples_query = 0;
  // Scratch.
  std::vector<uint32_t> id_pixels;
  std::vector<float> readback, rgb_rows;
  Plane<SurfaceHit> hits;
  Plane<vec3f> rgb;
  Plane<float> target_dist;
  SplatDrawList draw;
  std::vector<ParticleInstance> instances;
  ChannelImage image;

  Impl() {
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glGenVertexArrays(1, &vao);
    glGenVertexArrays(1, &particle_vao);
    glGenVertexArrays(1, &empty_vao);
    glGenBuffers(1, &mesh_vbo);
    glGenBuffers(1, &mesh_ibo);
    glGenBuffers(1, &particle_vbo);
    glGenQueries(1, &samples_query);
    opaque_prog = link("the opaque pass", with_version(glsl::kOpaqueVertex), with_version(glsl::kOpaqueFragment));
    distance_prog = link("the distance map", with_version(glsl::kFullscreenVertex), with_version(glsl::kDistanceFragment));
    target_distance_prog =
        link("the target's distance map", with_version(glsl::kFullscreenVertex), with_version(glsl::kTargetDistanceFragment));
    compose_prog = link("the composition", with_version(glsl::kFullscreenVertex), with_version(glsl::kComposeFragment));
    layer_prog = link("the layer composition", with_version(glsl::kFullscreenVertex), with_version(glsl::kLayerFragment));
    check_gl("set-up");
  }
  ~Impl() {
    for (auto& p : particle_progs) glDeleteProgram(p.second);
    for (GLuint p : {opaque_prog, distance_prog, target_distance_prog, compose_prog, layer_prog})
      if (p) glDeleteProgram(p);
    GLuint bufs[] = {mesh_vbo, mesh_ibo, particle_vbo};
    glDeleteBuffers(3, bufs);
    glDeleteVertexArrays(1, &vao);
    glDeleteVertexArrays(1, &particle_vao);
    glDeleteVertexArrays(1, &empty_vao);
    glDeleteQueries(1, &samples_query);
    // Textures and framebuffers go before the context (members destroyed
    // in reverse order: ctx last).
  }

  GLuint particle_program(SplatMethod m) {
    for (auto& p : particle_progs)
      if (p.first == m) return p.second;
    const std::string fs =
        std::string(glsl::kVersion) + glsl::kParticleFragmentHead + kGlslFragmentPrelude + m->glsl + glsl::kParticleFragmentMain;
    const GLuint p = link(std::string("method ") + m->name, with_version(glsl::kParticleVertex), fs);
    particle_progs.push_back({m, p});
    return p;
  }

  void upload_meshes(const Scene& s) {
    std::vector<float> v;
    std::vector<uint32_t> idx;
    mesh_first_index.clear();
    mesh_first_vertex.clear();
    for (const Mesh& m : s.meshes) {
      mesh_first_vertex.push_back(v.size() / 3);
      mesh_first_index.push_back(idx.size());
      for (const vec3f& p : m.positions) v.insert(v.end(), {p.x, p.y, p.z});
      idx.insert(idx.end(), m.indices.begin(), m.indices.end());
    }
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, mesh_vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh_ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx.size() * sizeof(uint32_t)), idx.data(), GL_STATIC_DRAW);
  }

  // Pass 1: depth and visibility buffer, then the distance maps.
  void opaque_pass(const Scene& s, const View& view, const std::vector<mat4>& world, const SplatOptions& opt, const View& tview,
                   SplatStats& st) {
    const int W = view.width, H = view.height;
    depth.ensure(W, H, GL_DEPTH_COMPONENT32F);
    ids.ensure(W, H, GL_RG32UI);
    opaque_fb.bind({&ids}, &depth);
    glViewport(0, 0, W, H);
    const GLuint zero[4] = {0, 0, 0, 0};
    glClearBufferuiv(GL_COLOR, 0, zero);
    const float far_depth = 0.0f;  // reversed Z: 0 is infinitely far
    glClearBufferfv(GL_DEPTH, 0, &far_depth);
    if (!s.instances.empty()) {
      st.opaque_pass = true;
      upload_meshes(s);
      glEnable(GL_DEPTH_TEST);
      glDepthFunc(GL_GREATER);  // the nearest wins; ties: the first drawn, as the CPU's
      glDisable(GL_CULL_FACE);
      glDisable(GL_BLEND);
      glUseProgram(opaque_prog);
      glUniform2f(glGetUniformLocation(opaque_prog, "u_focal"), float(1.0 / view.tan_half_x), float(1.0 / view.tan_half_y));
      glUniform1f(glGetUniformLocation(opaque_prog, "u_znear"), float(view.znear));
      glBindVertexArray(vao);
      glBindBuffer(GL_ARRAY_BUFFER, mesh_vbo);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh_ibo);
      glEnableVertexAttribArray(0);
      glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
      const GLint mv_loc = glGetUniformLocation(opaque_prog, "u_model_view"), inst_loc = glGetUniformLocation(opaque_prog, "u_instance");
      for (size_t i = 0; i < s.instances.size(); ++i) {
        const MeshInstance& inst = s.instances[i];
        const Mesh& mesh = s.meshes[size_t(inst.mesh)];
        const glm::mat4 mv(view.camera_from_world * world[size_t(inst.node)]);
        glUniformMatrix4fv(mv_loc, 1, GL_FALSE, &mv[0][0]);
        glUniform1ui(inst_loc, GLuint(i));
        glDrawElementsBaseVertex(GL_TRIANGLES, GLsizei(mesh.indices.size()), GL_UNSIGNED_INT,
                                 reinterpret_cast<const void*>(mesh_first_index[size_t(inst.mesh)] * sizeof(uint32_t)),
                                 GLint(mesh_first_vertex[size_t(inst.mesh)]));
        st.triangles += mesh.indices.size() / 3;
      }
      glDisable(GL_DEPTH_TEST);
    }
    // The distance map, stored as the CPU renderer stores it.
    distance.ensure(W, H, opt.distance_half ? GL_R16F : GL_R32F);
    distance_fb.bind({&distance});
    glUseProgram(distance_prog);
    bind_texture(distance_prog, "u_depth", 0, depth);
    glUniform2f(glGetUniformLocation(distance_prog, "u_tan_half"), float(view.tan_half_x), float(view.tan_half_y));
    glUniform2f(glGetUniformLocation(distance_prog, "u_size"), float(W), float(H));
    glUniform1f(glGetUniformLocation(distance_prog, "u_znear"), float(view.znear));
    glBindVertexArray(empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // At the target.
    const int tw = tview.width, th = tview.height;
    target_distance.ensure(tw, th, GL_R32F);
    target_distance_fb.bind({&target_distance});
    glViewport(0, 0, tw, th);
    glUseProgram(target_distance_prog);
    bind_texture(target_distance_prog, "u_distance", 0, distance);
    glUniform1i(glGetUniformLocation(target_distance_prog, "u_scale"), opt.particle_scale);
    glUniform2i(glGetUniformLocation(target_distance_prog, "u_out"), W, H);
    glUniform2i(glGetUniformLocation(target_distance_prog, "u_target"), tw, th);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    check_gl("the opaque pass");
  }

  // The visibility buffer shaded on the CPU with the shared module, and
  // uploaded for the composition.
  void shade_opaque(const Scene& s, const View& view, const std::vector<mat4>& world, const Lighting& lighting) {
    const int W = view.width, H = view.height;
    opaque_rgb.ensure(W, H, GL_RGBA32F);
    hits.reset(W, H);
    if (!s.instances.empty()) {
      opaque_fb.bind({&ids}, &depth);
      id_pixels.resize(size_t(W) * size_t(H) * 2);
      glReadBuffer(GL_COLOR_ATTACHMENT0);
      glPixelStorei(GL_PACK_ALIGNMENT, 4);
      glReadPixels(0, 0, W, H, GL_RG_INTEGER, GL_UNSIGNED_INT, id_pixels.data());
      for (int yg = 0; yg < H; ++yg)
        for (int x = 0; x < W; ++x) {
          const uint32_t* id = &id_pixels[(size_t(yg) * size_t(W) + size_t(x)) * 2];
          if (id[0] == 0 || id[0] > s.instances.size()) continue;
          const int y = H - 1 - yg;
          const int instance = int(id[0] - 1);
          const Mesh& mesh = s.meshes[size_t(s.instances[size_t(instance)].mesh)];
          if (size_t(id[1]) >= mesh.indices.size() / 3) continue;
          const uint32_t* tri = &mesh.indices[3 * size_t(id[1])];
          const mat4 m = view.camera_from_world * world[size_t(s.instances[size_t(instance)].node)];
          const vec3 p0 = transform_point(m, vec3(mesh.positions[tri[0]]));
          const vec3 e1 = transform_point(m, vec3(mesh.positions[tri[1]])) - p0, e2 = transform_point(m, vec3(mesh.positions[tri[2]])) - p0;
          const TriangleHit h = ray_triangle(-p0, camera_ray_direction(view, x + 0.5, y + 0.5), e1, e2);
          hits(x, y) = SurfaceHit{instance, int(id[1]), h.b1, h.b2, h.t};
        }
    }
    shade_surface_hits(s, view, world, lighting, hits, rgb);
    rgb_rows.resize(size_t(W) * size_t(H) * 4);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        float* o = &rgb_rows[(size_t(H - 1 - y) * size_t(W) + size_t(x)) * 4];
        const vec3f& c = rgb(x, y);
        o[0] = c.x;
        o[1] = c.y;
        o[2] = c.z;
        o[3] = 1.0f;
      }
    bind_for_upload(opaque_rgb.id);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, W, H, GL_RGBA, GL_FLOAT, rgb_rows.data());
  }

  // The scene's detail atlases, stacked in one R32F texture (every frame,
  // as the meshes), and the black-body table (once).
  void upload_details(const Scene& s) {
    int w = 1, h = 0;
    detail_row.clear();
    for (const DetailTexture& t : s.details) {
      detail_row.push_back(h);
      w = std::max(w, t.frames * t.width);
      h += t.height;
    }
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    if (w > max_size || h > max_size)
      throw Error({"", "backend"}, "gl: the scene's detail textures need a " + std::to_string(w) + "x" + std::to_string(h) +
                                         " texture, beyond this device's GL_MAX_TEXTURE_SIZE " + std::to_string(max_size));
    detail.ensure(w, std::max(h, 1), GL_R32F);
    std::vector<float> texels(size_t(w) * size_t(std::max(h, 1)), 0.5f);
    for (size_t k = 0; k < s.details.size(); ++k) {
      const DetailTexture& t = s.details[k];
      for (int y = 0; y < t.height; ++y)
        std::copy(t.texels.begin() + ptrdiff_t(size_t(y) * size_t(t.frames * t.width)), t.texels.begin() + ptrdiff_t(size_t(y + 1) * size_t(t.frames * t.width)),
                  texels.begin() + ptrdiff_t(size_t(detail_row[k] + y) * size_t(w)));
    }
    bind_for_upload(detail.id);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, std::max(h, 1), GL_RED, GL_FLOAT, texels.data());
    if (!blackbody.id) {
      const BlackBodyTable& bb = blackbody_table();
      blackbody.ensure(int(bb.rgb.size()), 1, GL_RGBA32F);
      std::vector<float> rgba;
      for (const vec3f& c : bb.rgb) rgba.insert(rgba.end(), {c.x, c.y, c.z, 1.0f});
      bind_for_upload(blackbody.id);
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, int(bb.rgb.size()), 1, GL_RGBA, GL_FLOAT, rgba.data());
    }
  }

  // The draw list from the target's distance map (read back), as the CPU
  // renderer builds it.
  void build_particles(const Scene& s, const Pose& pose, const View& tview, const Lighting& lighting, const SplatOptions& opt,
                       SplatStats& st) {
    const int tw = tview.width, th = tview.height;
    target_distance_fb.bind({&target_distance});
    readback.resize(size_t(tw) * size_t(th));
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, tw, th, GL_RED, GL_FLOAT, readback.data());
    target_dist.resize(tw, th);
    for (int y = 0; y < th; ++y) std::memcpy(target_dist.row(y), &readback[size_t(th - 1 - y) * size_t(tw)], size_t(tw) * sizeof(float));
    build_draw_list(s, pose, tview, lighting, target_dist, opt, st, draw);
    upload_details(s);
    instances.resize(draw.splats.size());
    for (size_t i = 0; i < draw.splats.size(); ++i) {
      const Splat& sp = draw.splats[i];
      ParticleInstance& pi = instances[i];
      pi = ParticleInstance{{sp.p.x, sp.p.y, sp.p.z, sp.r}, {sp.tau, sp.inv_r, float(sp.phase), 0.0f}, {sp.scatter.x, sp.scatter.y, sp.scatter.z},
                            {sp.base.x, sp.base.y, sp.base.z}, {float(sp.x0), float(sp.y0), float(sp.x1), float(sp.y1)},
                            {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0}};
      if (!sp.detail) continue;
      // The values shade_band's detailed fragment reads, in the same floats.
      const DetailTexture& tex = s.details[size_t(sp.detail->texture)];
      const vec3f ambient(double(sp.albedo) * lighting.ambient);
      const float emit = (1.0f - sp.albedo) * float(lighting.emission_scale);
      const float at[4] = {float(sp.detail_at.x), float(sp.detail_at.y), float(sp.detail_at.z), sp.kelvin};
      const float tx[4] = {float(detail_row[size_t(sp.detail->texture)]), float(tex.width), float(tex.height), float(tex.frames)};
      const float rd[4] = {float(tex.fps), float(sp.detail->scale), float(sp.detail->amplitude), float(sp.detail->t1)};
      const float fire[4] = {1.0f, sp.fire ? 1.0f : 0.0f, emit, 0.0f};
      std::copy(at, at + 4, pi.detail_at);
      std::copy(tx, tx + 4, pi.detail_tex);
      std::copy(rd, rd + 4, pi.detail_read);
      std::copy(fire, fire + 4, pi.detail_fire);
      pi.ambient[0] = ambient.x;
      pi.ambient[1] = ambient.y;
      pi.ambient[2] = ambient.z;
    }
    layers.clear();
    if (opt.separate_layers) group_layers(s);
    // The phase tables, one row each.
    const int rows = std::max<int>(1, int(draw.phase_tables.size()));
    phase.ensure(256, rows, GL_R32F);
    std::vector<float> pt(size_t(256) * size_t(rows), 0.0f);
    for (size_t k = 0; k < draw.phase_tables.size(); ++k)
      std::copy(draw.phase_tables[k].v.begin(), draw.phase_tables[k].v.end(), pt.begin() + ptrdiff_t(k * 256));
    bind_for_upload(phase.id);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 256, rows, GL_RED, GL_FLOAT, pt.data());
  }

  // Separate layers: the CPU renderer's order (layer_order, as
  // shade_layers draws them); the instances regrouped so that each layer
  // is one range.
  void group_layers(const Scene& s) {
    std::vector<ParticleInstance> grouped;
    grouped.reserve(instances.size());
    for (const int system : layer_order(s, draw.splats)) {
      Layer l;
      l.first = grouped.size();
      for (size_t i = 0; i < draw.splats.size(); ++i)
        if (draw.splats[i].system == system) grouped.push_back(instances[i]);
      l.count = grouped.size() - l.first;
      layers.push_back(l);
    }
    instances.swap(grouped);
  }

  // Pass 2.
  void particle_pass(const View& tview, const Lighting& lighting, const SplatOptions& opt, float time, SplatStats& st) {
    const int tw = tview.width, th = tview.height;
    colour.ensure(tw, th, target_format(opt));
    sums.ensure(tw, th, GL_RGBA32F);
    particle_fb.bind({&colour, &sums});
    glViewport(0, 0, tw, th);
    const float clear_colour[4] = {0, 0, 0, 1}, clear_sums[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, clear_colour);
    glClearBufferfv(GL_COLOR, 1, clear_sums);
    if (instances.empty()) return;
    const GLuint prog = particle_program(opt.method);
    glUseProgram(prog);
    glEnable(GL_BLEND);
    glBlendFuncSeparatei(0, GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE_MINUS_SRC_ALPHA);
    glBlendFunci(1, GL_ONE, GL_ONE);
    const int quad = opt.method->quad == QuadPlacement::centre ? 0 : opt.method->quad == QuadPlacement::far ? 1 : 2;
    glUniform1i(glGetUniformLocation(prog, "u_quad"), quad);
    glUniform2f(glGetUniformLocation(prog, "u_focal"), float(1.0 / tview.tan_half_x), float(1.0 / tview.tan_half_y));
    glUniform1f(glGetUniformLocation(prog, "u_znear"), float(tview.znear));
    glUniform2f(glGetUniformLocation(prog, "u_target"), float(tw), float(th));
    glUniform2f(glGetUniformLocation(prog, "u_tan_half"), float(tview.tan_half_x), float(tview.tan_half_y));
    glUniform1f(glGetUniformLocation(prog, "u_fade"), float(opt.soft_fade));
    const vec3 light_cam = mat3(tview.camera_from_world) * lighting.light_dir;
    glUniform3f(glGetUniformLocation(prog, "u_light"), float(light_cam.x), float(light_cam.y), float(light_cam.z));
    bind_texture(prog, "u_target_distance", 0, target_distance);
    bind_texture(prog, "u_phase", 1, phase);
    bind_texture(prog, "u_detail", 2, detail);
    bind_texture(prog, "u_blackbody", 3, blackbody);
    glUniform1f(glGetUniformLocation(prog, "u_time"), time);
    glBindVertexArray(particle_vao);
    glBindBuffer(GL_ARRAY_BUFFER, particle_vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(instances.size() * sizeof(ParticleInstance)), instances.data(), GL_STREAM_DRAW);
    const GLsizei stride = sizeof(ParticleInstance);
    const size_t offsets[kInstanceAttributes] = {offsetof(ParticleInstance, centre_r),    offsetof(ParticleInstance, medium),
                                                 offsetof(ParticleInstance, scatter),     offsetof(ParticleInstance, base),
                                                 offsetof(ParticleInstance, box),         offsetof(ParticleInstance, detail_at),
                                                 offsetof(ParticleInstance, detail_tex),  offsetof(ParticleInstance, detail_read),
                                                 offsetof(ParticleInstance, detail_fire), offsetof(ParticleInstance, ambient)};
    const GLint sizes[kInstanceAttributes] = {4, 4, 3, 3, 4, 4, 4, 4, 4, 3};
    // The instance attributes from instance `first` on (a layer's range:
    // pointers moved, not a base instance, which not every driver honours).
    auto point_attributes = [&](size_t first) {
      for (GLuint a = 0; a < GLuint(kInstanceAttributes); ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(first * sizeof(ParticleInstance) + offsets[a]));
        glVertexAttribDivisor(a, 1);
      }
    };
    point_attributes(0);
    glBeginQuery(GL_SAMPLES_PASSED, samples_query);
    // Instances are drawn in order, and GL blends each pixel's fragments
    // in primitive order: far to near, as sorted.
    if (layers.empty()) {
      glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, GLsizei(instances.size()));
    } else {
      // Separate layers (the article's): each system into a target of its
      // own, laid over what is behind it by blending: L = L_layer +
      // T_layer L, T = T_layer T, sums added.
      layer_colour.ensure(tw, th, target_format(opt));
      layer_sums.ensure(tw, th, GL_RGBA32F);
      for (const Layer& l : layers) {
        layer_fb.bind({&layer_colour, &layer_sums});
        glClearBufferfv(GL_COLOR, 0, clear_colour);
        glClearBufferfv(GL_COLOR, 1, clear_sums);
        glUseProgram(prog);
        glBlendFuncSeparatei(0, GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE_MINUS_SRC_ALPHA);
        glBlendFunci(1, GL_ONE, GL_ONE);
        glBindVertexArray(particle_vao);
        point_attributes(l.first);
        glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, GLsizei(l.count));
        particle_fb.bind({&colour, &sums});
        glUseProgram(layer_prog);
        bind_texture(layer_prog, "u_layer_colour", 4, layer_colour);
        bind_texture(layer_prog, "u_layer_sums", 5, layer_sums);
        glBlendFuncSeparatei(0, GL_ONE, GL_SRC_ALPHA, GL_ZERO, GL_SRC_ALPHA);
        glBlendFunci(1, GL_ONE, GL_ONE);
        glBindVertexArray(empty_vao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
      }
    }
    glEndQuery(GL_SAMPLES_PASSED);
    glDisable(GL_BLEND);
    GLuint64 n = 0;
    glGetQueryObjectui64v(samples_query, GL_QUERY_RESULT, &n);
    // Less the layer compositions' fragments: one per target pixel and layer.
    const GLuint64 composed = GLuint64(layers.size()) * GLuint64(tw) * GLuint64(th);
    st.fragments = n >= composed ? n - composed : 0;
    check_gl("the particle pass");
  }

  // Pass 3, and the read-back.
  void compose(const View& view, const View& tview, const SplatOptions& opt) {
    const int W = view.width, H = view.height;
    out_rgba.ensure(W, H, GL_RGBA32F);
    out_dtth.ensure(W, H, GL_RGBA32F);
    out_frag.ensure(W, H, GL_RGBA32F);
    compose_fb.bind({&out_rgba, &out_dtth, &out_frag});
    glViewport(0, 0, W, H);
    glUseProgram(compose_prog);
    bind_texture(compose_prog, "u_colour", 0, colour);
    bind_texture(compose_prog, "u_sums", 1, sums);
    bind_texture(compose_prog, "u_target_distance", 2, target_distance);
    bind_texture(compose_prog, "u_distance", 3, distance);
    bind_texture(compose_prog, "u_opaque", 4, opaque_rgb);
    glUniform1i(glGetUniformLocation(compose_prog, "u_scale"), opt.particle_scale);
    glUniform1i(glGetUniformLocation(compose_prog, "u_nearest_depth"), opt.upsample == Upsample::nearest_depth ? 1 : 0);
    glUniform2i(glGetUniformLocation(compose_prog, "u_out"), W, H);
    glUniform2i(glGetUniformLocation(compose_prog, "u_target"), tview.width, tview.height);
    glBindVertexArray(empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    check_gl("the composition");
    static const std::vector<std::string> kChannels = {"R", "G", "B", "A", "distance", "tau", "transmittance", "hits", "fragments"};
    image.width = W;
    image.height = H;
    image.names = kChannels;
    image.data.resize(size_t(W) * size_t(H) * kChannels.size());
    // Read back, flipped to sbv's rows (row 0 on top).
    for (int k = 0; k < 3; ++k) {
      read_rgba(k, W, H, readback);
      const int first = k * 4, count = k == 2 ? 1 : 4;
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          const float* in = &readback[(size_t(H - 1 - y) * size_t(W) + size_t(x)) * 4];
          for (int c = 0; c < count; ++c) image.at(x, y, first + c) = in[c];
        }
    }
    check_gl("the read-back");
  }
};

GlRenderer::GlRenderer() : impl_(std::make_unique<Impl>()) {}
GlRenderer::~GlRenderer() = default;

const GlDevice& GlRenderer::device() const { return impl_->ctx.device; }

unsigned GlRenderer::compile_program(const std::string& name, const std::string& vertex, const std::string& fragment) {
  return link(name, vertex, fragment);
}

const ChannelImage& GlRenderer::render(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                                       SplatStats* stats_out) {
  const auto start = std::chrono::steady_clock::now();
  if (!opt.method) throw Error({"", "method"}, "no splatting method given");
  if (opt.particle_scale != 1 && opt.particle_scale != 2 && opt.particle_scale != 4 && opt.particle_scale != 8)
    throw Error({"", "particle_scale"}, "expected 1, 2, 4 or 8, got " + std::to_string(opt.particle_scale));
  check_gl_support(opt);
  SplatStats st;
  st.particles = particle_count(scene);
  const View view = make_view(scene, camera, t, width, height);
  const TargetSize ts = particle_target_size(width, height, opt.particle_scale);
  const View tview = make_view(scene, camera, t, ts.width, ts.height);
  st.target_width = ts.width;
  st.target_height = ts.height;
  const Pose pose = scene_pose(scene, t);
  const Lighting lighting = scene_lighting(scene, t);
  Impl& g = *impl_;
  g.opaque_pass(scene, view, pose.world, opt, tview, st);
  g.shade_opaque(scene, view, pose.world, lighting);
  g.build_particles(scene, pose, tview, lighting, opt, st);
  g.particle_pass(tview, lighting, opt, float(t), st);
  g.compose(view, tview, opt);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = st;
  return g.image;
}

}  // namespace sbv
