// `sbv merge`: the results of `sbv validate --shard K/N` runs joined into
// the results of one run over all their frames.
#pragma once

#include <sbv/util/api.h>

#include <sbv/app/validation.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace sbv {
SBV_API_BEGIN

// One shard's results.json.
struct ShardFile {
  std::string path;
  nlohmann::json j;
  int index = 0;  // its "shard.index"
};

// Reads and checks a shard's results.json (schema, "shard", the fields a
// merge reads). Throws sbv::Error with the file and JSON pointer.
ShardFile read_shard(const std::string& path);

// The shards' results joined as one run's, gates not yet evaluated: frames
// concatenated in shard order; figures over frames recomputed from the
// frames' own entries in frame order (temporal FLIP: the mean of its
// per-pair differences, summed in the same order as one run sums them) or
// taken as the worst of the shards' (popping: each shard scored the pairs
// ending at its frames, its warm-up frames giving the ones across the
// boundary; the earliest of equal scores wins). Every per-pixel statistic
// (mean, RMSE, counts, percentiles) belongs to one frame and is copied, so
// the merged numbers are those of the unsharded run, bit for bit. Throws
// sbv::Error (file and pointer) when a shard is missing or given twice, or
// the shards come from different runs (scene, options, sbv version).
// Each metric group of `groups` joins its own method-level results (its
// row's merge).
nlohmann::json merge_shards(std::vector<ShardFile> shards, const std::vector<MetricGroup>& groups = metric_groups());

SBV_API_END
}  // namespace sbv
