// Synthetic particle clouds for the benchmarks: one system at the origin
// node, a camera at the origin looking down -Z (yfov 60 degrees).
#pragma once

#include <sbv/scene/scene.h>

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

// The renderer benchmarks' frame: n smoke particles filling the middle
// third of a 60-degree view at depth 10 (half-extent 0.58 tan(30 deg) 10).
inline Scene screen_third_cloud(int n) {
  const double h = 0.58 * std::tan(pi / 6) * 10.0;
  return particle_cloud(
      n, 7,
      [h](const std::function<double()>& u) {
        const double x = h * (2 * u() - 1), y = h * (2 * u() - 1);
        return vec3(x, y, -10.0 + 2.0 * (2 * u() - 1));
      },
      [n](double) { return n > 5000 ? 0.25 : 0.5; }, 0.6, 0.3);
}

}  // namespace sbv::bench
