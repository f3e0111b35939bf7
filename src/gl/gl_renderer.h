// The article's pipeline as a real OpenGL renderer (`sbv render --backend
// gl`): OpenGL 4.3 core with GLSL, headless through EGL (Mesa's llvmpipe
// here, a vendor's driver where there is a GPU). Three passes, as the
// article's Fig. 5.1.9:
//
//  1. opaque: the meshes rasterised by GL into a reversed-Z float depth
//     buffer and a visibility buffer (instance, triangle); the distance map
//     converted from depth on the GPU (float32 or float16 storage), and the
//     surfaces shaded from the visibility buffer with sbv's shading module,
//     so a colour difference measures rasterisation, not two shaders;
//  2. particles: camera-facing quads placed by the vertex shader as the
//     method's row says (centre, far, silhouette), the method's GLSL
//     fragment function (its row's `glsl`), blended by GL into a particle
//     target at 1/s resolution (RGBA32F, RGBA16F or RGBA8, plus an RGBA32F
//     target for tau, hits and fragments), one layer target per particle
//     system with separate layers; the phase function, the detail textures
//     and the black-body table read from textures;
//  3. composition: bilinear or nearest-depth upsampling over the opaque
//     colour, into float targets read back and flipped to sbv's row order.
//
// The draw list (culling, the far-to-near sort, each particle's shading
// constants) is the CPU renderer's (splat/frame.h). Output channels are
// render_splat's: R G B A distance tau transmittance hits fragments.
#pragma once

#include <sbv/util/api.h>

#include <sbv/splat/splat.h>
#include <sbv/util/image.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace sbv {
SBV_API_BEGIN

// The device the context runs on, as GL and EGL name it.
struct GlDevice {
  std::string vendor, renderer, version, egl;
};

// A GLSL shader that did not compile or link: which program, the line of
// its source the driver names (0: none named) and that line, and the
// driver's log. A bug in sbv's GLSL or the driver, not in the user's input.
class GlslError : public std::runtime_error {
 public:
  GlslError(const std::string& program, int line, const std::string& source_line, const std::string& log);
  int line() const { return line_; }

 private:
  int line_;
};

// What the OpenGL backend draws; throws sbv::Error naming the option it
// does not support (the error budget's exact stages, which are the CPU
// renderer's).
void check_gl_support(const SplatOptions& opt);

class GlRenderer {
 public:
  // Creates the headless context. Throws sbv::Error at --backend when there
  // is no EGL (libEGL.so.1, a display) or no OpenGL 4.3 core context with
  // clip control (GL 4.5 or ARB_clip_control).
  GlRenderer();
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  const GlDevice& device() const;

  // Renders scene.cameras[camera] at time t, as render_splat does; the
  // image stays valid until the next render(). Meshes are uploaded on the
  // first frame of a scene and kept while the same Scene is drawn.
  const ChannelImage& render(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                             SplatStats* stats);

  // Compiles and links a program from vertex and fragment GLSL (for tests):
  // throws GlslError naming `name` otherwise; returns the program's GL name.
  unsigned compile_program(const std::string& name, const std::string& vertex, const std::string& fragment);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

SBV_API_END
}  // namespace sbv
