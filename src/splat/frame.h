// The CPU renderer's frame stages that another backend of the same
// pipeline reuses (the OpenGL one, src/gl/): the opaque surfaces shaded
// from a visibility buffer with the shared shading module, and the particle
// pass's draw list (culled, sorted far to near, shading constants), so that
// a difference between the backends measures rasterisation and shader
// arithmetic, not two scene set-ups. Internal: not installed.
#pragma once

#include <sbv/scene/animation.h>
#include <sbv/shade/shade.h>
#include <sbv/splat/passes.h>
#include <sbv/util/plane.h>

#include <vector>

namespace sbv {

// The nearest surface at a pixel: instance and triangle, barycentrics of
// vertices 1 and 2, and the distance along the pixel ray (instance < 0:
// none).
struct SurfaceHit {
  int instance = -1, triangle = -1;
  double b1 = 0, b2 = 0, depth = inf;
};

// The surfaces' radiance towards the eye per output pixel (black where
// there is none), as the CPU renderer's deferred shading computes it.
void shade_surface_hits(const Scene& scene, const View& view, const std::vector<mat4>& world, const Lighting& lighting,
                        const Plane<SurfaceHit>& hits, Plane<vec3f>& rgb);

// The particle pass's draw list for the target view `tview`, given the
// distance map at the target (per texel, the nearest surface it covers):
// the particles culled (near plane, frustum, wholly behind the surfaces),
// sorted far to near by centre distance (ties: particle order), with their
// shading constants and quads placed as opt.method places them (a
// silhouette quad's pixel box in x0..x1, y0..y1); phase tables numbered by
// first use. Counts go to `stats`.
struct SplatDrawList {
  std::vector<Splat> splats;
  std::vector<PhaseTable> phase_tables;
};
void build_draw_list(const Scene& scene, const Pose& pose, const View& tview, const Lighting& lighting, const Plane<float>& target_distance,
                     const SplatOptions& opt, SplatStats& stats, SplatDrawList& out);

// Separate layers: the particle systems that have splats, farthest first
// by the mean centre distance of their splats (ties: system order).
std::vector<int> layer_order(const Scene& scene, const std::vector<Splat>& splats);

}  // namespace sbv
