// Benchmark of the OpenGL backend (src/gl/), not run by ctest. Run:
//   build/tests/sbv_bench_gl --benchmark_counters_tabular=true
// The frame of sbv_bench_splat (512 x 512, n smoke particles over a third
// of the screen) per method and particle target, on whatever device EGL
// gives (llvmpipe without a GPU; the label names it), beside the CPU
// renderer on 2 threads in the same run. A GL frame is the whole pipeline
// as `sbv render --backend gl` runs it: the draw list on the CPU, the
// three passes, and the read-back of every output channel.
#include "bench_scenes.h"
#include <sbv/gl/gl_renderer.h>
#include <sbv/splat/splat.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

namespace sbv {
namespace {

GlRenderer& gl() {
  static GlRenderer r;
  return r;
}

SplatOptions options(SplatMethod m, int scale) {
  SplatOptions o;
  o.method = m;
  o.particle_scale = scale;
  return o;
}

// Args: particles, particle-target scale.
void BM_GlFrame512(benchmark::State& state, SplatMethod method) {
  const Scene s = bench::screen_third_cloud(int(state.range(0)));
  const SplatOptions o = options(method, int(state.range(1)));
  SplatStats st;
  for (auto _ : state) benchmark::DoNotOptimize(gl().render(s, 0, 0.0, 512, 512, o, &st));
  state.counters["fps"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mfrag"] = benchmark::Counter(double(st.fragments) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(std::string(method->name) + " on " + gl().device().renderer);
}

void BM_CpuFrame512(benchmark::State& state, SplatMethod method) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Scene s = bench::screen_third_cloud(int(state.range(0)));
  const SplatOptions o = options(method, int(state.range(1)));
  SplatStats st;
  SplatRenderer renderer;
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(s, 0, 0.0, 512, 512, o, &st));
  state.counters["fps"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mfrag"] = benchmark::Counter(double(st.fragments) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(std::string(method->name) + " on the CPU, 2 threads");
}

}  // namespace
}  // namespace sbv

int main(int argc, char** argv) {
  using namespace sbv;
  for (const char* m : {"spherical", "spherical-article", "planar", "soft"})
    for (auto [name, fn] : {std::pair{"BM_GlFrame512/", BM_GlFrame512}, std::pair{"BM_CpuFrame512/", BM_CpuFrame512}})
      benchmark::RegisterBenchmark((std::string(name) + m).c_str(), fn, splat_method(m))
          ->ArgsProduct({{1000, 10000}, {1, 8}})
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
