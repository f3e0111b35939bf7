// Synthetic particle clouds for the benchmarks: one system at the origin
// node, a camera at the origin looking down -Z (yfov 60 degrees).
#pragma once

#include "scene/scene.h"

#include <functional>
#include <random>

namespace sbv::bench {

// n particles; place(rng uniform in [0,1)) -> centre; radius(u) -> radius.
inline Scene particle_cloud(int n, uint64_t seed, const std::function<vec3(const std::function<double()>&)>& place,
                            const std::function<double(double)>& radius, double density, double albedo) {
  Scene s;
  s.nodes.resize(1);
  s.roots = {0};
  ParticleSystem ps;
  ps.node = 0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::function<double()> next = [&] { return u(rng); };
  for (int i = 0; i < n; ++i) {
    ps.positions.push_back(place(next));
    ps.radius.push_back(radius(next()));
    ps.density.push_back(density);
    ps.albedo.push_back(albedo);
  }
  s.particles.push_back(ps);
  Camera cam;
  cam.yfov = pi / 3;
  cam.aspect = 1.0;
  cam.znear = 0.1;
  s.cameras.push_back(cam);
  return s;
}

}  // namespace sbv::bench
