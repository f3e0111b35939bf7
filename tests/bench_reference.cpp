// Benchmarks of the exact reference (not run by ctest). Run:
//   build/tests/sbv_bench_reference --benchmark_counters_tabular=true
// Counters: Mrays = millions of camera rays per second.
#include "bench_scenes.h"
#include <sbv/scene/animation.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/trace/embree_scene.h>
#include <sbv/trace/reference.h>
#include <sbv/util/heap.h>

#include <benchmark/benchmark.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <random>

namespace sbv {
namespace {

constexpr int kSide = 256;  // rays: a 256 x 256 image

std::string source(const std::string& rel) { return std::string(SBV_SOURCE_DIR) + "/" + rel; }

// n random spheres filling a 60-degree view from the origin, sized so that a
// ray meets about 6-7 of them at n = 10k (about 0.7 at 1k, 66 at 100k).
Scene particle_cloud(int n) {
  return bench::particle_cloud(
      n, 42,
      [](const std::function<double()>& u) {
        const double z = -5.0 - 20.0 * u();
        const double h = -z * std::tan(pi / 6);
        const double x = (2 * u() - 1) * h;
        return vec3(x, (2 * u() - 1) * h, z);
      },
      [](double u) { return 0.125 + 0.11 * u; }, 0.5, 0.5);
}

std::vector<vec3> camera_rays(const View& v) {
  std::vector<vec3> rays;
  for (int y = 0; y < v.height; ++y)
    for (int x = 0; x < v.width; ++x) rays.push_back(camera_ray_direction(v, x + 0.5, y + 0.5));
  return rays;
}

void set_rate(benchmark::State& state, size_t rays) {
  state.counters["Mrays"] = benchmark::Counter(double(rays) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

// Nearest-hit triangle rays (Embree's broad phase, each candidate decided
// by the watertight test in double), no particles.
void BM_Triangles(benchmark::State& state, const char* model) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
  const Scene s = load_gltf(source(model));
  const View v = make_view(s, 0, 0.0, kSide, kSide);
  EmbreeDevice dev;
  TriangleBvh bvh(dev, s, scene_pose(s, 0.0), v.eye);
  const std::vector<vec3> rays = camera_rays(v);
  const mat3 rot(v.world_from_camera);
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        NearestSurface h;
        benchmark::DoNotOptimize(bvh.intersect(rot * rays[i], 0.0, &h));
      }
    });
  }
  set_rate(state, rays.size());
}
BENCHMARK_CAPTURE(BM_Triangles, duck, "scenes/real/Duck/glTF/Duck.gltf")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Triangles, flight_helmet, "scenes/real/FlightHelmet/glTF/FlightHelmet.gltf")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The cloud of n spheres, its BVH and the camera rays: what raw traversal
// needs, built before any timing.
struct RawCloud {
  explicit RawCloud(int n)
      : scene(particle_cloud(n)),
        view(make_view(scene, 0, 0.0, kSide, kSide)),
        particles(view_particles(scene, scene_pose(scene, 0.0), view, nullptr)),
        bvh(dev, particles),
        rays(camera_rays(view)),
        queries([this] { return bvh.query(); }) {}
  // Raw Embree all-hit traversal of every ray (the filter collects each
  // sphere once); returns the number of hits.
  size_t traverse() {
    std::atomic<size_t> total{0};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
      SphereBvh::Query& q = queries.local();
      size_t local = 0;
      for (size_t i = r.begin(); i != r.end(); ++i) {
        bvh.candidates(rays[i], inf, &q);
        local += q.ids.size();
      }
      total += local;
    });
    return total;
  }
  Scene scene;
  View view;
  std::vector<ViewParticle> particles;
  EmbreeDevice dev;
  SphereBvh bvh;
  std::vector<vec3> rays;
  tbb::enumerable_thread_specific<SphereBvh::Query> queries;
};

void BM_SpheresRawAllHits(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(1)));
  RawCloud cloud(int(state.range(0)));
  size_t hits = 0;
  for (auto _ : state) hits = cloud.traverse();
  set_rate(state, cloud.rays.size());
  state.counters["hits/ray"] = double(hits) / double(cloud.rays.size());
}
BENCHMARK(BM_SpheresRawAllHits)->ArgsProduct({{1000, 10000, 100000}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// The whole reference pipeline on the same rays: all hits + double
// recompute + sort + exact integration + sorted blend + image.
void BM_ReferencePipeline(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(1)));
  const Scene s = particle_cloud(int(state.range(0)));
  ReferenceOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(render_reference(s, 0, 0.0, kSide, kSide, o, nullptr));
  set_rate(state, size_t(kSide) * kSide);
}
BENCHMARK(BM_ReferencePipeline)->ArgsProduct({{1000, 10000, 100000}, {1, 2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// The same without the article's sorted blend beside the exact integral
// (what `sbv validate` runs when the budget is not asked for).
void BM_ReferencePipelineNoBlend(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(1)));
  const Scene s = particle_cloud(int(state.range(0)));
  ReferenceOptions o;
  o.blend = false;
  for (auto _ : state) benchmark::DoNotOptimize(render_reference(s, 0, 0.0, kSide, kSide, o, nullptr));
  set_rate(state, size_t(kSide) * kSide);
}
BENCHMARK(BM_ReferencePipelineNoBlend)->ArgsProduct({{1000, 10000, 100000}, {2}})->UseRealTime()->Unit(benchmark::kMillisecond);

// The pipeline's speed as a fraction of raw traversal, both timed in each
// iteration on the same rays (2 threads). "Raw" is rtcIntersect1 over the
// sphere BVH with the filter that collects every hit once, the BVH built
// beforehand; the pipeline is render_reference without the sorted blend:
// view setup, the sphere search (arg 2: 0 = bins, the default; 1 = Embree's
// BVH, built in the pipeline's time), the exact chords, optical depths, the
// sorted sweep of exact integration and the image. Counter `ratio` = raw
// time / pipeline time (the goal: >= 0.85).
void BM_ReferenceVsRaw(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  RawCloud cloud(int(state.range(0)));
  ReferenceOptions o;
  o.blend = false;
  o.spheres = state.range(1) == 0 ? SphereSearch::bins : SphereSearch::bvh;
  state.SetLabel(to_string(o.spheres));
  double raw = 0, pipeline = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(cloud.traverse());
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(render_reference(cloud.scene, 0, 0.0, kSide, kSide, o, nullptr));
    const auto t2 = std::chrono::steady_clock::now();
    raw += std::chrono::duration<double>(t1 - t0).count();
    pipeline += std::chrono::duration<double>(t2 - t1).count();
  }
  state.counters["ratio"] = raw / pipeline;
  state.counters["raw_ms"] = 1e3 * raw / double(state.iterations());
  state.counters["pipeline_ms"] = 1e3 * pipeline / double(state.iterations());
}
BENCHMARK(BM_ReferenceVsRaw)->ArgsProduct({{1000, 10000, 100000}, {0, 1}})->UseRealTime()->Unit(benchmark::kMillisecond);

// The same image without a BVH: every particle tested on every ray.
void BM_ReferenceBruteForce(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Scene s = particle_cloud(int(state.range(0)));
  ReferenceOptions o;
  o.spheres = SphereSearch::all;
  for (auto _ : state) benchmark::DoNotOptimize(render_reference(s, 0, 0.0, kSide, kSide, o, nullptr));
  set_rate(state, size_t(kSide) * kSide);
}
BENCHMARK(BM_ReferenceBruteForce)->Arg(1000)->Arg(10000)->UseRealTime()->Unit(benchmark::kMillisecond);

// A 512 x 512 reference frame of the bundled duck-smoke scene.
void BM_DuckSmokeFrame512(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
  const Scene s = load_gltf(source("scenes/duck-smoke/duck-smoke.gltf"));
  ReferenceOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(render_reference(s, 0, 0.0, 512, 512, o, nullptr));
  set_rate(state, size_t(512) * 512);
}
BENCHMARK(BM_DuckSmokeFrame512)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sbv

// Freed memory kept for the next block, as sbv keeps it (keep_freed_memory):
// without it a pipeline run that allocates its image, bins and segments
// anew takes a fault on each fresh page.
int main(int argc, char** argv) {
  sbv::keep_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
