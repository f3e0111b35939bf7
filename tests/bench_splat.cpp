// Benchmarks of the splatting renderer (not run by ctest). Run:
//   build/tests/sbv_bench_splat --benchmark_counters_tabular=true
// A 512 x 512 frame of n smoke particles filling the middle third of the
// screen; counters: fps (frames per second) and Mfrag (million particle
// fragments per second).
#include "splat/splat.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>

namespace sbv {
namespace {

Scene cloud(int n) {
  Scene s;
  s.nodes.resize(1);
  s.roots = {0};
  ParticleSystem ps;
  ps.node = 0;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // Half-extent 0.58 tan(30 deg) of the view at depth 10: a third of the area.
  const double h = 0.58 * std::tan(pi / 6) * 10.0;
  for (int i = 0; i < n; ++i) {
    ps.positions.push_back(vec3(h * u(rng), h * u(rng), -10.0 + 2.0 * u(rng)));
    ps.radius.push_back(n > 5000 ? 0.25 : 0.5);
    ps.density.push_back(0.6);
    ps.albedo.push_back(0.3);
  }
  s.particles.push_back(ps);
  Camera cam;
  cam.yfov = pi / 3;
  cam.aspect = 1.0;
  cam.znear = 0.1;
  s.cameras.push_back(cam);
  return s;
}

// Args: particles, particle-target scale, method.
void BM_SplatFrame512(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Scene s = cloud(int(state.range(0)));
  SplatOptions o;
  o.particle_scale = int(state.range(1));
  o.method = kAllSplatMethods[state.range(2)];
  SplatStats st;
  for (auto _ : state) benchmark::DoNotOptimize(render_splat(s, 0, 0.0, 512, 512, o, &st));
  state.counters["fps"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mfrag"] = benchmark::Counter(double(st.fragments) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(to_string(o.method));
}
// Frames per second against particle-target size (spherical).
BENCHMARK(BM_SplatFrame512)->ArgsProduct({{1000, 10000}, {1, 2, 4, 8}, {3}})->UseRealTime()->Unit(benchmark::kMillisecond);
// Fragment rate of each method at full resolution, 10k particles.
BENCHMARK(BM_SplatFrame512)->ArgsProduct({{10000}, {1}, {0, 1, 2, 4}})->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sbv

BENCHMARK_MAIN();
