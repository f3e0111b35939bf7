// Benchmarks of the splatting renderer (not run by ctest). Run:
//   build/tests/sbv_bench_splat --benchmark_counters_tabular=true
// A 512 x 512 frame of n smoke particles filling the middle third of the
// screen; counters: fps (frames per second) and Mfrag (million particle
// fragments per second).
#include "bench_scenes.h"
#include "splat/splat.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>

namespace sbv {
namespace {

// Half-extent 0.58 tan(30 deg) of the view at depth 10: a third of the area.
Scene cloud(int n) {
  const double h = 0.58 * std::tan(pi / 6) * 10.0;
  return bench::particle_cloud(
      n, 7,
      [h](const std::function<double()>& u) {
        const double x = h * (2 * u() - 1), y = h * (2 * u() - 1);
        return vec3(x, y, -10.0 + 2.0 * (2 * u() - 1));
      },
      [n](double) { return n > 5000 ? 0.25 : 0.5; }, 0.6, 0.3);
}

// Args: particles, particle-target scale.
void BM_SplatFrame512(benchmark::State& state, SplatMethod method) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Scene s = cloud(int(state.range(0)));
  SplatOptions o;
  o.particle_scale = int(state.range(1));
  o.method = method;
  SplatStats st;
  // One renderer for every frame, as a real-time renderer keeps its targets.
  SplatRenderer renderer;
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(s, 0, 0.0, 512, 512, o, &st));
  state.counters["fps"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mfrag"] = benchmark::Counter(double(st.fragments) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(to_string(o.method));
}

}  // namespace
}  // namespace sbv

int main(int argc, char** argv) {
  using namespace sbv;
  // Frames per second against particle-target size (spherical).
  benchmark::RegisterBenchmark("BM_SplatFrame512/spherical", BM_SplatFrame512, splat_method("spherical"))
      ->ArgsProduct({{1000, 10000}, {1, 2, 4, 8}})
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond);
  // Fragment rate of every method of the table at full resolution, 10k particles.
  for (const SplatMethodInfo& m : splat_methods())
    benchmark::RegisterBenchmark(("BM_SplatMethod/" + std::string(m.name)).c_str(), BM_SplatFrame512, &m)
        ->Args({10000, 1})
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
