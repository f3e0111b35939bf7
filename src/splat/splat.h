// The splatting renderer under test, on the CPU and deterministic: an
// opaque pass (software rasterizer: colour and a distance map), a particle
// pass (camera-facing quads sorted back to front, one of the fragment
// methods of splat/method.h), a particle target at 1/s of the output resolution, and
// composition (docs/design.md, "The renderer under test"). Output channels
// match `sbv reference`.
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/camera.h>
#include <sbv/splat/method.h>
#include <sbv/util/image.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

enum class Upsample { bilinear, nearest_depth };
const char* to_string(Upsample u);  // "bilinear", "nearest-depth" (the option values)

struct SplatOptions {
  SplatMethod method = find_splat_method("spherical");
  int particle_scale = 1;         // particle target at 1/s of the output: 1, 2, 4 or 8
  Upsample upsample = Upsample::bilinear;
  bool distance_half = false;     // store the distance map as float16
  bool target_8bit = false;       // particle target 8 bits per channel (else float)
  bool target_half = false;       // particle target float16 per channel (a GPU's RGBA16F)
  double soft_fade = 0.25;        // the fading methods' fade distance, scene units (> 0)
  bool separate_layers = false;   // each particle system into its own target, layers composited back to front (the article's); false: one sorted target
  bool phase_table = true;        // the phase function from a 256-entry table (the article's texture); false: analytic
  bool blackbody_table = true;    // detailed fire's colour per fragment from the black-body table (the article's BBRad); false: Planck-CIE

  // Error-budget switches: each replaces one approximation by its exact
  // counterpart, so the validator can tell how much of the error it causes.
  bool exact_d = false;           // ray-centre distance d from the true pixel ray
  bool exact_centre = false;      // interval centred at the closest point t_c (not |Q|)
  bool exact_coverage = false;    // quads cover the sphere's perspective silhouette
  bool exact_fragment = false;    // the exact fragment (spherical-exact's) instead of the method's own formula
  // Exact distance map (output resolution, row-major) used instead of the
  // rasterised one; the opaque colour is still rasterised. Not owned.
  const std::vector<float>* distance_map = nullptr;
};

// The renderer's options as the command line and the Python module spell
// them (`--particle-scale`, `particle_scale=`), before they are checked.
struct SplatSettings {
  std::string method = "spherical";
  int particle_scale = 1;
  std::string upsample = "bilinear";        // or nearest-depth
  std::string distance_storage = "float32";  // or float16
  std::string target_storage = "float";      // or 8bit, half
  double fade = 0.25;
  std::string layers = "joint";              // or separate
};

// SplatOptions from settings; throws sbv::Error naming the option
// ("--upsample") and what it expects.
SplatOptions splat_options(const SplatSettings& s);

// One shaded particle fragment, for per-fragment metrics.
struct SplatFragment {
  int x = 0, y = 0;           // particle-target pixel
  int system = -1, index = -1;  // the particle: Scene::particles[system], element index
  float ds = 0.0f;            // the ray length inside the particle the method used (planar: the full chord)
  float alpha = 0.0f;         // its opacity (may be negative: spherical-article)
};

// A stretch of a fragment log where the renderer made it (one band's log).
struct FragmentSpan {
  const SplatFragment* data = nullptr;
  size_t size = 0;
};

struct SplatStats {
  double seconds = 0.0;
  bool opaque_pass = false;       // false: no meshes
  size_t triangles = 0;           // triangles submitted
  uint64_t opaque_fragments = 0;
  size_t particles = 0;           // in the scene
  size_t particles_drawn = 0;     // rasterised
  ParticleCull culled;            // before fragments: near plane, frustum
  size_t culled_behind = 0;       // wholly behind the visible surface
  uint64_t fragments = 0;         // particle fragments shaded
  uint64_t fragments_contributing = 0;  // with alpha != 0
  int target_width = 0;
  int target_height = 0;
};

// Size of the particle target for an output of width x height at 1/scale:
// ceil(width / scale) x ceil(height / scale), the same view frustum.
struct TargetSize {
  int width = 0, height = 0;
};
TargetSize particle_target_size(int width, int height, int scale);

// Rounds to the nearest float16 value (round to nearest even), as a
// half-float render target stores it.
float round_to_half(float x);

// Renders scene.cameras[camera] at time t: channels R G B A distance tau
// transmittance hits fragments (docs/commands.md, "sbv render").
// With `fragments`, every shaded fragment is also recorded there, in a
// deterministic order.
ChannelImage render_splat(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                          SplatStats* stats, std::vector<SplatFragment>* fragments = nullptr);

// The same renderer keeping its targets and scratch from frame to frame, as
// a GPU keeps its render targets: a frame of the size and particle count of
// the last one allocates nothing. The image is the same as render_splat's.
// One per thread.
class SplatRenderer {
 public:
  SplatRenderer();
  ~SplatRenderer();
  SplatRenderer(SplatRenderer&&) noexcept;
  SplatRenderer& operator=(SplatRenderer&&) noexcept;

  // The frame; the reference stays valid until the next render().
  const ChannelImage& render(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                             SplatStats* stats, std::vector<SplatFragment>* fragments = nullptr);
  // The frame and its fragment log left where the renderer's bands made
  // it: `fragments` holds their stretches in log order (the fragments of
  // render()'s log, in its order, without copying them into one vector),
  // valid until the next render with a log, or the renderer's end.
  const ChannelImage& render(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                             SplatStats* stats, std::vector<FragmentSpan>& fragments);
  // Moves the last frame out (the next render allocates its image anew).
  ChannelImage take_image();

 private:
  struct Frame;
  // Both renders: the log copied into one vector (`flat`), or its bands'
  // stretches (`spans`), or none.
  const ChannelImage& render_logged(const Scene& scene, int camera, double t, int width, int height, const SplatOptions& opt,
                                    SplatStats* stats, std::vector<SplatFragment>* flat, std::vector<FragmentSpan>* spans);
  std::unique_ptr<Frame> frame_;
};

SBV_API_END
}  // namespace sbv
