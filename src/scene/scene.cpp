#include <sbv/scene/scene.h>

namespace sbv {

size_t particle_count(const Scene& scene) {
  size_t n = 0;
  for (const auto& ps : scene.particles) n += ps.positions.size();
  return n;
}

const char* to_string(ParticleKind k) {
  switch (k) {
    case ParticleKind::smoke: return "smoke";
    case ParticleKind::dust: return "dust";
    case ParticleKind::fire: return "fire";
  }
  return "?";
}

const char* to_string(LightType t) {
  switch (t) {
    case LightType::directional: return "directional";
    case LightType::point: return "point";
    case LightType::spot: return "spot";
  }
  return "?";
}

const char* to_string(CameraType t) {
  return t == CameraType::perspective ? "perspective" : "orthographic";
}

}  // namespace sbv
