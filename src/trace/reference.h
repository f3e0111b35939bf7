// The exact reference (docs/design.md, "Placement relative to the eye",
// "Triangles", "Error bounds", "Radiance"): per pixel ray, the exact distance to the
// first opaque surface, every particle interval on the ray in double,
// optical depth under the chosen density model, and radiance by exact
// integration along the ray (with the sorted blend of exact alphas beside
// it, so compositing error can be isolated).
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/camera.h>
#include <sbv/shade/volume.h>
#include <sbv/util/image.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// How the reference finds the particles a camera ray may meet; each
// candidate is then tested exactly (ray_sphere_chord, in double), so every
// search gives the same image, bit for bit (`--spheres`).
enum class SphereSearch { bins, bvh, all };
struct SphereSearchInfo {
  const char* name;
  const char* help;
  SphereSearch search;
};
const std::vector<SphereSearchInfo>& sphere_searches();  // bins (the default), bvh, all
SphereSearch sphere_search(const std::string& name);     // throws sbv::Error at --spheres if unknown
const char* to_string(SphereSearch s);

// Faults the stress suite plants in the reference to prove that each of
// its rows can fail (src/trace/stress.cpp, docs/stress.md); none
// outside it.
enum class Fault { none, world_then_camera, float_triangles, naive_discriminant, ignore_zfar, alpha_one_minus_t };
struct FaultInfo {
  const char* name;
  const char* help;
  Fault fault;
};
const std::vector<FaultInfo>& faults();  // every Fault but none
const char* to_string(Fault f);

struct ReferenceOptions {
  int spp = 1;  // N: N x N stratified samples per pixel (stratum centres)
  DensityModel density = density_model("article");
  SphereSearch spheres = SphereSearch::bins;  // how rays find their particles (same image from each)
  bool blend = true;  // also the article's sorted blend (channels blend.R/G/B); off: those channels are 0
  Fault fault = Fault::none;
};

// The Embree the reference was built with ("Embree 3.13.5").
const char* embree_version();

// Checks a samples-per-pixel side (1..16); throws sbv::Error at --spp.
int checked_spp(int spp);

// What the reference did and skipped.
struct ReferenceStats {
  double seconds = 0.0;
  uint64_t rays = 0;               // camera rays (pixels x spp^2)
  uint64_t triangle_rays = 0;      // rays traced against triangles
  uint64_t particle_rays = 0;      // rays that queried the particles
  uint64_t skipped_rays = 0;       // rays no particle's projection covers: no particle query
  uint64_t candidates = 0;         // particles tested exactly: the pixel's bins, Embree's hits (inflated spheres) or all
  uint64_t segments = 0;           // particle intervals on rays after exact test and clipping
  size_t triangles = 0;
  size_t particles = 0;            // in the scene
  size_t particles_in_view = 0;    // after culling
  ParticleCull culled;
  bool triangle_bvh = false;       // false: the scene has no meshes
  bool sphere_bvh = false;         // an Embree sphere BVH was built (SphereSearch::bvh with a particle in view)
};

// Channel names of the reference image, in order (docs/commands.md, "Channels").
extern const char* const kReferenceChannels[];
extern const int kReferenceChannelCount;

// Renders the exact reference of scene.cameras[camera] at time t.
// `progress` (may be empty) is called with the fraction of rows done.
ChannelImage render_reference(const Scene& scene, int camera, double t, int width, int height, const ReferenceOptions& opt,
                              ReferenceStats* stats, const std::function<void(double)>& progress = {});

SBV_API_END
}  // namespace sbv
