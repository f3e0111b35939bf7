// Benchmarks of the splatting renderer (not run by ctest). Run:
//   build/tests/sbv_bench_splat --benchmark_counters_tabular=true
// A 512 x 512 frame of n smoke particles filling the middle third of the
// screen; counters: fps (frames per second) and Mfrag (million particle
// fragments per second).
#include "bench_scenes.h"
#include <sbv/metrics/metrics.h>
#include <sbv/scene/camera.h>
#include <sbv/splat/splat.h>
#include <sbv/util/heap.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <random>
#include <vector>

namespace sbv {
namespace {

Scene cloud(int n) { return bench::screen_third_cloud(n); }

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

// validate's per-fragment match (fragment_metrics) of one spherical frame's
// fragment log against its exact pairs; arg: particles. Counter Mfrag:
// million logged fragments matched per second. The allocator is set as
// sbv sets it (keep_freed_memory, in main()).
void BM_FragmentMetrics(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Scene s = cloud(int(state.range(0)));
  SplatOptions o;
  o.method = splat_method("spherical");
  std::vector<SplatFragment> log;
  render_splat(s, 0, 0.0, 512, 512, o, nullptr, &log);
  const View view = make_view(s, 0, 0.0, 512, 512);
  const std::vector<ExactPair> exact = exact_pairs(s, view, 0.0, Plane<float>(512, 512, float(inf)));
  // As validate shares it between methods, the pairs' index is made once.
  const PairIndex index = index_pairs(view, exact);
  const std::vector<FragmentSpan> spans = {{log.data(), log.size()}};
  for (auto _ : state) benchmark::DoNotOptimize(fragment_metrics(s, view, spans, exact, index));
  state.counters["Mfrag"] = benchmark::Counter(double(log.size()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["pairs"] = double(exact.size());
}

// validate's exact (pixel, particle) pairs of the same frame, into storage
// kept between frames; arg: particles.
void BM_ExactPairs(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Scene s = cloud(int(state.range(0)));
  const View view = make_view(s, 0, 0.0, 512, 512);
  const Plane<float> distance(512, 512, float(inf));
  std::vector<ExactPair> pairs;  // kept from frame to frame, as validate keeps it
  for (auto _ : state) exact_pairs(s, view, 0.0, distance, pairs);
  state.counters["Mpairs"] = benchmark::Counter(double(pairs.size()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

// ---- the roofline of this machine, measured in the same run ---------------
//
// The spherical fragment (spherical.h + shader_exp + blend_texel in
// passes.h) in float operations, counting each add, multiply, compare,
// select, min, max and sqrt as one: quad distance 7, disc test and clamp 2,
// two square roots and their operands 4, the clipped interval 7, the
// density 4, the exponential 30, the blend 25: about 80 per fragment. It
// reads 24 bytes (ray slopes and cosine, distance map, phase) and reads and
// writes the texel's 7 floats (56 bytes): 80 bytes, from L2 (a band of 16
// target rows is 16 x 512 x 28 bytes = 229 KiB).
constexpr double kFlopsPerFragment = 80.0;
constexpr double kBytesPerFragment = 80.0;

// Peak float operations per second of `threads` cores on 4-wide vectors
// (the width the renderer is compiled for): eight independent chains of
// a = a * m + c (a multiply and an add, not fused), 2 flops per lane.
void BM_RooflineFlops(benchmark::State& state) {
  using v4 = float __attribute__((vector_size(16)));
  const int threads = int(state.range(0));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  constexpr int kIters = 1 << 22;
  for (auto _ : state) {
    tbb::parallel_for(0, threads, [&](int) {
      v4 a[8], m = {0.999999f, 0.999999f, 0.999999f, 0.999999f}, c = {1e-7f, 1e-7f, 1e-7f, 1e-7f};
      for (int k = 0; k < 8; ++k) a[k] = v4{1.0f, 2.0f, 3.0f, float(k)};
      for (int i = 0; i < kIters; ++i)
        for (int k = 0; k < 8; ++k) a[k] = a[k] * m + c;
      float sum = 0;
      for (int k = 0; k < 8; ++k) sum += a[k][0] + a[k][3];
      benchmark::DoNotOptimize(sum);
    });
  }
  const double flops = double(threads) * kIters * 8 * 4 * 2;  // per iteration
  state.counters["Gflops"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mfrag_roof"] = benchmark::Counter(flops / kFlopsPerFragment * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

// Bandwidth of `threads` cores reading and writing a working set of
// state.range(1) KiB each (a += b * s, 12 bytes a float): 229 KiB is a
// band of the target (L2), 64 MiB is memory.
void BM_RooflineBytes(benchmark::State& state) {
  const int threads = int(state.range(0));
  const size_t n = size_t(state.range(1)) * 1024 / 12;
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  std::vector<std::vector<float>> a(size_t(threads), std::vector<float>(n, 1.0f)), b(size_t(threads), std::vector<float>(n, 2.0f));
  const size_t reps = std::max<size_t>(1, (size_t(64) << 20) / (12 * n));
  for (auto _ : state) {
    tbb::parallel_for(0, threads, [&](int t) {
      float* x = a[size_t(t)].data();
      const float* y = b[size_t(t)].data();
      for (size_t r = 0; r < reps; ++r) {
        for (size_t i = 0; i < n; ++i) x[i] += y[i] * 0.5f;
        benchmark::ClobberMemory();
      }
    });
  }
  const double bytes = double(threads) * double(reps) * double(n) * 12.0;
  state.counters["GBps"] = benchmark::Counter(bytes * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mfrag_roof"] = benchmark::Counter(bytes / kBytesPerFragment * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace
}  // namespace sbv

int main(int argc, char** argv) {
  using namespace sbv;
  // Freed memory kept for the next block, as sbv keeps it. Without it
  // fresh pages (a fault each) are most of BM_FragmentMetrics' time.
  keep_freed_memory();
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
  benchmark::RegisterBenchmark("BM_ExactPairs", BM_ExactPairs)->Arg(10000)->UseRealTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_FragmentMetrics", BM_FragmentMetrics)->Arg(10000)->UseRealTime()->Unit(benchmark::kMillisecond);
  // The roofline: compute and bandwidth ceilings in fragments per second,
  // to read beside BM_SplatFrame512's Mfrag.
  benchmark::RegisterBenchmark("BM_RooflineFlops", BM_RooflineFlops)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_RooflineBytes", BM_RooflineBytes)
      ->ArgsProduct({{2}, {229, 65536}})
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
