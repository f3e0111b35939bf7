// Sharded validation: shard ranges, warm-up frames, the merge of shards'
// results (equal to one run over all frames, bit for bit) and the reference
// cache on disk.
#include <sbv/app/merge.h>
#include <sbv/app/validation.h>
#include <sbv/scene/gltf_load.h>
#include "shard_util.h"
#include "test_util.h"
#include <sbv/util/error.h>
#include <sbv/util/version.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

namespace sbv {
namespace {

TEST(Shard, RangesCoverEveryFrameOnceAndWarmUpFromTheFramesBefore) {
  for (size_t frames = 1; frames <= 40; ++frames)
    for (int count = 1; count <= int(frames) && count <= 9; ++count)
      for (int history : {0, 1, 7}) {
        size_t next = 0, smallest = frames, largest = 0;
        for (int k = 1; k <= count; ++k) {
          const ShardRange r = shard_range(frames, k, count, history);
          EXPECT_EQ(r.first, next) << frames << " frames, shard " << k << "/" << count;
          EXPECT_GT(r.end, r.first);
          EXPECT_EQ(r.warmup, std::min(r.first, size_t(history)));
          smallest = std::min(smallest, r.end - r.first);
          largest = std::max(largest, r.end - r.first);
          next = r.end;
        }
        EXPECT_EQ(next, frames);
        EXPECT_LE(largest - smallest, 1u) << "shards as even as integers allow";
      }
  EXPECT_THROW(shard_range(5, 0, 3, 1), Error);
  EXPECT_THROW(shard_range(5, 4, 3, 1), Error);
  EXPECT_THROW(shard_range(2, 1, 3, 1), Error);  // more shards than frames
  try {
    shard_range(5, 4, 3, 1);
  } catch (const Error& e) {
    EXPECT_EQ(e.where().path, "shard");
  }
}

// Timings and bookkeeping left out: what two runs must agree on exactly.
nlohmann::json comparable(nlohmann::json j) {
  if (j.is_object()) {
    for (const char* k : {"seconds", "render_seconds", "metric_seconds", "shard", "cache", "provenance"}) j.erase(k);
    for (auto& [k, v] : j.items()) v = comparable(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = comparable(v);
  }
  return j;
}

TEST(Shard, MergedShardsEqualTheWholeRunAndNeedTheirWarmUp) {
  const Scene scene = load_gltf(test::source_path("scenes/flythrough/flythrough.gltf"));
  ValidateOptions opt;
  opt.width = opt.height = 24;
  opt.methods = {find_splat_method("spherical"), find_splat_method("planar")};
  opt.metrics = {"pixel", "popping", "flip"};
  for (int i = 0; i < 9; ++i) opt.times.push_back(1.5 + 0.02 * i);
  opt.times.erase(opt.times.begin());  // 8 frames, from t = 1.52
  const nlohmann::json whole = comparable(run_validation(scene, opt).results);
  for (int count : {2, 3}) {
    const nlohmann::json merged = comparable(merged_shards(scene, opt, count, true));
    EXPECT_EQ(merged.dump(), whole.dump()) << count << " shards";
  }
  // Negative control: shards that start cold lose the pairs across their
  // boundaries (popping and temporal FLIP differ).
  const nlohmann::json cold = comparable(merged_shards(scene, opt, 3, false));
  EXPECT_NE(cold["results"]["planar"]["flip"].dump(), whole["results"]["planar"]["flip"].dump());
}

TEST(Shard, MergeRefusesMissingDuplicateAndForeignShards) {
  auto shard = [](int k, int n, int size) {
    nlohmann::json all = nlohmann::json::array();
    for (int i = 1; i <= n; ++i) all.push_back(double(i));
    nlohmann::json j = {{"schema", "sbv-results/1"}, {"scene", "a.gltf"}, {"times", {double(k)}},
                        {"options", {{"size", {size, size}}, {"times", {double(k)}}, {"metrics", {"pixel"}}, {"methods", {"planar"}}}},
                        {"reference", {{"seconds", 0.0}, {"frames", {nlohmann::json::object()}}}},
                        {"results", {{"planar", {{"frames", {nlohmann::json::object()}}}}}},
                        {"shard", {{"index", k}, {"count", n}, {"frames", {k - 1, k}}, {"warmup_times", nlohmann::json::array()},
                                   {"all_times", all}}},
                        {"provenance", test_provenance()}};
    return ShardFile{"s" + std::to_string(k) + ".json", j, k};
  };
  auto message = [](std::vector<ShardFile> s) {
    try {
      merge_shards(s);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("merged");
  };
  EXPECT_EQ(message({shard(1, 2, 8), shard(2, 2, 8)}), "merged");
  EXPECT_NE(message({shard(1, 3, 8), shard(3, 3, 8)}).find("shard 2 of 3 is missing"), std::string::npos);
  EXPECT_NE(message({shard(1, 2, 8), shard(1, 2, 8)}).find("given twice"), std::string::npos);
  EXPECT_NE(message({shard(1, 2, 8), shard(2, 2, 16)}).find("s2.json: /options/size: differs"), std::string::npos);
  EXPECT_NE(message({shard(1, 2, 8), shard(2, 3, 8)}).find("/shard/count"), std::string::npos);
  // Metric groups: a shard may lack one only where its frames are too few.
  ShardFile popping = shard(2, 2, 8);
  popping.j["options"]["metrics"] = {"pixel", "popping"};
  popping.j["shard"]["warmup_times"] = {1.0};  // 2 frames: popping runs
  EXPECT_EQ(message({shard(1, 2, 8), popping}), "merged") << "shard 1 has one frame: no popping";
  ShardFile lacking = shard(1, 2, 8);
  lacking.j["shard"]["warmup_times"] = {0.0};  // 2 frames, yet no popping: another run
  EXPECT_NE(message({lacking, popping}).find("s1.json: /options/metrics: is [\"pixel\"], expected [\"pixel\",\"popping\"]"),
            std::string::npos)
      << message({lacking, popping});
  // Shards of another run: other --frames, an edited scene, another
  // build; and shards whose fields a merge reads are missing or mistyped.
  ShardFile foreign = shard(2, 2, 8);
  foreign.j["shard"]["all_times"] = {1.0, 2.5};
  EXPECT_NE(message({shard(1, 2, 8), foreign}).find("s2.json: /shard/all_times: differs"), std::string::npos) << message({shard(1, 2, 8), foreign});
  ShardFile shifted = shard(2, 2, 8);
  shifted.j["times"] = {2.5};
  shifted.j["options"]["times"] = {2.5};
  EXPECT_NE(message({shard(1, 2, 8), shifted}).find("s2.json: /times/0: is 2.5, the run's frame 1 is at 2.0"), std::string::npos)
      << message({shard(1, 2, 8), shifted});
  ShardFile edited = shard(2, 2, 8);
  edited.j["provenance"] = test_provenance("aaaaaaaaaaaaaaaa");
  EXPECT_NE(message({shard(1, 2, 8), edited}).find("s2.json: /provenance/scene/hash: is \"aaaaaaaaaaaaaaaa\""), std::string::npos)
      << message({shard(1, 2, 8), edited});
  ShardFile rebuilt = shard(2, 2, 8);
  rebuilt.j["provenance"]["build"] = "0.0.1+gdeadbeef Debug";
  EXPECT_NE(message({shard(1, 2, 8), rebuilt}).find("s2.json: /provenance/build"), std::string::npos);
  ShardFile stringy = shard(2, 2, 8);
  stringy.j["results"]["planar"]["popping"] = {{"score", "0.5"}, {"where", nullptr}};
  EXPECT_NE(message({shard(1, 2, 8), stringy}).find("s2.json: /results/planar/popping/score: expected a number, got a string"),
            std::string::npos)
      << message({shard(1, 2, 8), stringy});
  ShardFile short_frames = shard(2, 2, 8);
  short_frames.j["results"]["planar"]["frames"] = nlohmann::json::array();
  EXPECT_NE(message({shard(1, 2, 8), short_frames}).find("s2.json: /results/planar/frames: holds 0 frames"), std::string::npos);
  ShardFile no_frames = shard(2, 2, 8);
  no_frames.j["results"]["planar"].erase("frames");
  EXPECT_NE(message({shard(1, 2, 8), no_frames}).find("s2.json: /results/planar/frames: missing"), std::string::npos);
  ShardFile odd = shard(2, 2, 8);
  odd.j["reference"]["frames"] = 7;
  EXPECT_NE(message({shard(1, 2, 8), odd}).find("s2.json: /reference/frames: expected an array, got a number"), std::string::npos);
  const std::string f = test::temp_dir("shard") + "/not_a_shard.json";
  std::ofstream(f) << R"({"schema": "sbv-results/1", "results": {}})";
  try {
    read_shard(f);
    ADD_FAILURE() << "read a results.json without \"shard\"";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not_a_shard.json: /shard: missing"), std::string::npos) << e.what();
  }
}

TEST(ReferenceCache, ASecondRunReadsWhatTheFirstWroteBitForBit) {
  const std::string path = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  const Scene scene = load_gltf(path);
  ValidateOptions opt;
  opt.width = 32;
  opt.height = 24;
  opt.methods = {find_splat_method("spherical")};
  opt.metrics = {"pixel", "budget"};
  opt.times = {0.0, 0.5};
  ReferenceCache first;
  first.dir = test::temp_dir("refcache");
  first.scene_key = scene_content_hash(path);
  opt.reference_cache = &first;
  const ValidateOutput a = run_validation(scene, opt);
  EXPECT_EQ(first.hits, 0u);
  EXPECT_EQ(first.misses, 2u);
  ReferenceCache second;  // another process: memory empty, the folder full
  second.dir = first.dir;
  second.scene_key = first.scene_key;
  opt.reference_cache = &second;
  const ValidateOutput b = run_validation(scene, opt);
  EXPECT_EQ(second.hits, 2u);
  EXPECT_EQ(second.misses, 0u);
  EXPECT_EQ(a.reference.names, b.reference.names);
  EXPECT_EQ(a.reference.data, b.reference.data);
  EXPECT_EQ(comparable(a.results).dump(), comparable(b.results).dump());
  // Another size, time or density is another key: a miss.
  ReferenceCache third = second;
  third.frames.clear();
  third.hits = third.misses = 0;
  opt.reference_cache = &third;
  opt.density = density_model("constant");
  run_validation(scene, opt);
  EXPECT_EQ(third.hits, 0u);
  EXPECT_EQ(third.misses, 2u);
  // The key is the content, not the path: a copy of the folder keys the
  // same; a changed scene file, or a changed buffer or image it names, not.
  const std::string dir = test::temp_dir("refcache_scene");
  for (const char* f : {"duck-smoke.gltf", "Duck0.bin", "DuckCM.png"})
    std::filesystem::copy_file(test::source_path(std::string("scenes/duck-smoke/") + f), dir + "/" + f);
  EXPECT_EQ(scene_content_hash(dir + "/duck-smoke.gltf"), first.scene_key);
  std::ofstream(dir + "/DuckCM.png", std::ios::app) << " ";
  const std::string texture_changed = scene_content_hash(dir + "/duck-smoke.gltf");
  EXPECT_NE(texture_changed, first.scene_key);
  std::ofstream(dir + "/duck-smoke.gltf", std::ios::app) << " ";
  EXPECT_NE(scene_content_hash(dir + "/duck-smoke.gltf"), texture_changed);
}

// The files a glTF names by URI (not data:), from its JSON: the test's own
// reading, independent of scene_content_hash's.
std::set<std::string> named_files(const std::string& gltf) {
  std::set<std::string> out;
  if (gltf.size() > 4 && gltf.substr(gltf.size() - 4) == ".glb") return out;  // the bundled GLBs name no files
  std::ifstream f(gltf);
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
  for (const char* list : {"buffers", "images"})
    if (j.is_object() && j.contains(list))
      for (const auto& item : j[list])
        if (item.contains("uri") && item["uri"].get<std::string>().rfind("data:", 0) != 0)
          out.insert(std::filesystem::path(item["uri"].get<std::string>()).filename().string());
  return out;
}

TEST(ReferenceCache, EveryModelIsKeyedByItsContentAndWhatItNames) {
  // Every model under scenes/ (the Khronos samples and the bundled scenes,
  // .gltf with external buffers and images, embedded, .glb): a copy of its
  // folder keys the same; a byte added to the scene file or to any file it
  // names changes the key; a file it does not name does not.
  namespace fs = std::filesystem;
  int models = 0, named = 0;
  for (const std::string& model : test::every_model()) {
    const fs::path src(model);
    const std::string dir = test::temp_dir("keyed");
    for (const auto& e : fs::directory_iterator(src.parent_path()))
      if (e.is_regular_file()) fs::copy_file(e.path(), dir + "/" + e.path().filename().string());
    const std::string copy = dir + "/" + src.filename().string();
    const std::string key = scene_content_hash(model);
    EXPECT_EQ(scene_content_hash(copy), key) << model;
    std::ofstream(dir + "/unrelated.txt") << "not named by the scene";
    EXPECT_EQ(scene_content_hash(copy), key) << model << ": a file the scene does not name changed its key";
    const std::set<std::string> files = named_files(model);
    for (const std::string& name : files) {
      if (!fs::is_regular_file(dir + "/" + name)) continue;  // in a subfolder: not copied
      std::ofstream(dir + "/" + name, std::ios::app) << "x";
      EXPECT_NE(scene_content_hash(copy), key) << model << ": " << name << " changed, the key did not";
      ++named;
      break;  // one named file per model is enough (the helmet's textures are large)
    }
    std::ofstream(copy, std::ios::app) << " ";
    EXPECT_NE(scene_content_hash(copy), key) << model;
    ++models;
  }
  EXPECT_GE(models, 14);
  EXPECT_GE(named, 8) << "models with external buffers or images";
}

TEST(ReferenceCache, HostileFilesAreKeyedAsTheLoaderReadsThem) {
  // tests/data/hostile: truncated GLBs, a URI that is a folder or outside
  // the scene's folder (/etc/passwd), deep nesting, huge counts. Keying
  // reads files as the loader does: it never crashes, and it refuses (a
  // located error) only files the loader refuses too, so a scene that
  // validates always has a key; one naming a file outside its folder is
  // refused, not read.
  int n = 0, keyed = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::source_path("tests/data/hostile"))) {
    const std::string path = e.path().string();
    bool loads = true;
    try {
      load_gltf(path);
    } catch (const Error&) {
      loads = false;
    }
    try {
      EXPECT_EQ(scene_content_hash(path).size(), 16u) << path;
      ++keyed;
    } catch (const Error& err) {
      EXPECT_FALSE(loads) << path << " loads but has no key: " << err.what();
      EXPECT_NE(std::string(err.what()).find(e.path().filename().string()), std::string::npos) << err.what();
    }
    ++n;
  }
  EXPECT_GE(n, 18);
  EXPECT_GE(keyed, 1);
  EXPECT_THROW(scene_content_hash(test::source_path("tests/data/hostile/sec_buffer_etc_passwd.gltf")), Error);
  EXPECT_THROW(scene_content_hash(test::source_path("tests/data/hostile/nope.gltf")), Error);
}

}  // namespace
}  // namespace sbv
