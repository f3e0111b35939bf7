// Sharded runs in the tests: the provenance the CLI adds to a shard's
// results, and a run split into shards and merged (test_shard.cpp,
// test_groups.cpp).
#pragma once

#include <sbv/app/merge.h>
#include <sbv/app/validation.h>
#include <sbv/util/version.h>

#include <string>
#include <vector>

namespace sbv {

// What sbv validate records of where results came from (the CLI adds it).
inline nlohmann::json test_provenance(const std::string& scene_hash = "0123456789abcdef") {
  return {{"build", sbv_build_id()}, {"scene", {{"file", "a.gltf"}, {"hash", scene_hash}, {"files", nlohmann::json::array()}}},
          {"options", {{"text", "sbv validate"}, {"hash", "fedcba9876543210"}}}};
}

// A run in `count` shards, each with the warm-up the groups of `groups`
// need (or none), merged by that table.
inline nlohmann::json merged_shards(const Scene& scene, ValidateOptions opt, int count, bool warmup,
                                    const std::vector<MetricGroup>& groups = metric_groups()) {
  const std::vector<double> all = opt.times;
  std::vector<ShardFile> files;
  for (int k = count; k >= 1; --k) {  // any order
    const ShardRange r = shard_range(all.size(), k, count, warmup ? metrics_history(opt.metrics, groups) : 0);
    ValidateOptions o = opt;
    o.times.assign(all.begin() + ptrdiff_t(r.first - r.warmup), all.begin() + ptrdiff_t(r.end));
    o.warmup = r.warmup;
    nlohmann::json j = run_validation(scene, o).results;
    const std::vector<double> warm(all.begin() + ptrdiff_t(r.first - r.warmup), all.begin() + ptrdiff_t(r.first));
    j["shard"] = {{"index", k}, {"count", count}, {"frames", {r.first, r.end}}, {"warmup_times", warm}, {"all_times", all}};
    j["provenance"] = test_provenance();
    files.push_back(ShardFile{"shard" + std::to_string(k) + ".json", j, k});
  }
  return merge_shards(files, groups);
}

}  // namespace sbv
