#include "metrics/merge.h"

#include "metrics/validation.h"
#include "util/atomic_file.h"
#include "util/error.h"

#include <algorithm>
#include <map>
#include <set>

namespace sbv {

ShardFile read_shard(const std::string& path) {
  ShardFile s{path, nlohmann::json::parse(read_file(path), nullptr, false), 0};
  if (s.j.is_discarded() || !s.j.is_object()) throw Error({path, ""}, "not JSON");
  if (s.j.value("schema", "") != "sbv-results/1") throw Error({path, "/schema"}, "expected \"sbv-results/1\" (a results.json of sbv validate)");
  if (!s.j.contains("shard") || !s.j["shard"].is_object())
    throw Error({path, "/shard"}, "missing: not the results of a sharded run (sbv validate --shard K/N)");
  for (const char* k : {"index", "count"})
    if (!s.j["shard"].contains(k) || !s.j["shard"][k].is_number_integer()) throw Error({path, std::string("/shard/") + k}, "expected an integer");
  for (const char* k : {"results", "reference", "times"})
    if (!s.j.contains(k)) throw Error({path, std::string("/") + k}, "missing");
  s.index = s.j["shard"]["index"].get<int>();
  return s;
}

nlohmann::json merge_shards(std::vector<ShardFile> shards) {
  std::sort(shards.begin(), shards.end(), [](const ShardFile& a, const ShardFile& b) { return a.index < b.index; });
  const ShardFile& s0 = shards.front();
  const int count = s0.j["shard"]["count"].get<int>();
  for (size_t i = 0; i < shards.size(); ++i) {
    const ShardFile& s = shards[i];
    if (s.j["shard"]["count"].get<int>() != count)
      throw Error({s.path, "/shard/count"}, "differs from " + s0.path + "'s " + std::to_string(count) + ": shards of different runs");
    if (s.index != int(i) + 1)
      throw Error({s.path, "/shard/index"}, s.index == int(i) ? "shard " + std::to_string(s.index) + " given twice"
                                                                     : "shard " + std::to_string(i + 1) + " of " + std::to_string(count) + " is missing");
    nlohmann::json a = s.j["options"], b = s0.j["options"];
    a.erase("times");
    b.erase("times");
    a.erase("metrics");  // checked below: a one-frame first shard runs no popping
    b.erase("metrics");
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key()) || a[it.key()] != it.value())
        throw Error({s.path, "/options/" + it.key()}, "differs from " + s0.path + "'s (" + it.value().dump() + "): shards of different runs");
    if (s.j["scene"] != s0.j["scene"]) throw Error({s.path, "/scene"}, "differs from " + s0.path + "'s");
    if (s.j.value("sbv_version", "") != s0.j.value("sbv_version", ""))
      throw Error({s.path, "/sbv_version"}, "differs from " + s0.path + "'s: every shard must come from one sbv");
  }
  if (int(shards.size()) != count)
    throw Error({s0.path, "/shard/count"}, std::to_string(count) + " shards, " + std::to_string(shards.size()) + " given");

  nlohmann::json m = s0.j;
  for (const char* k : {"gates", "gate_summary", "pass", "run_differences", "command_line", "shard"}) m.erase(k);
  nlohmann::json times = nlohmann::json::array(), ref_frames = nlohmann::json::array();
  double ref_seconds = 0;
  uint64_t hits = 0, misses = 0;
  bool cached = false;
  std::set<std::string> metrics;
  for (const ShardFile& s : shards) {
    for (const auto& t : s.j["times"]) times.push_back(t);
    for (const auto& f : s.j["reference"]["frames"]) ref_frames.push_back(f);
    ref_seconds += s.j["reference"].value("seconds", 0.0);
    if (s.j["reference"].contains("cache")) {
      cached = true;
      hits += s.j["reference"]["cache"].value("hits", uint64_t(0));
      misses += s.j["reference"]["cache"].value("misses", uint64_t(0));
    }
    for (const auto& g : s.j["options"]["metrics"]) metrics.insert(g.get<std::string>());
  }
  nlohmann::json metric_list = nlohmann::json::array();
  for (const MetricGroup& g : metric_groups())
    if (metrics.count(g.name)) metric_list.push_back(g.name);
  // A shard may lack a group of the others only where its frames (with its
  // warm-up frames) are too few for it (a one-frame first shard: no popping).
  for (const ShardFile& s : shards) {
    const size_t frames = s.j["times"].size() + s.j["shard"].value("warmup_times", nlohmann::json::array()).size();
    nlohmann::json expected = nlohmann::json::array();
    for (const MetricGroup& g : metric_groups())
      if (metrics.count(g.name) && frames >= size_t(g.min_frames)) expected.push_back(g.name);
    if (s.j["options"].value("metrics", nlohmann::json::array()) != expected)
      throw Error({s.path, "/options/metrics"}, "is " + s.j["options"].value("metrics", nlohmann::json::array()).dump() + ", expected " +
                                                    expected.dump() + " as in the other shards: shards of different runs");
  }
  m["times"] = times;
  m["options"]["times"] = times;
  m["metrics"] = metric_list;
  m["options"]["metrics"] = metric_list;
  m["reference"] = {{"seconds", ref_seconds}, {"frames", ref_frames}};
  if (cached) m["reference"]["cache"] = {{"hits", hits}, {"misses", misses}};

  for (auto it = s0.j["results"].begin(); it != s0.j["results"].end(); ++it) {
    const std::string method = it.key();
    nlohmann::json r = {{"frames", nlohmann::json::array()}};
    double render_seconds = 0;
    nlohmann::json pop = nullptr;
    for (const ShardFile& s : shards) {
      if (!s.j["results"].contains(method)) throw Error({s.path, "/results/" + method}, "missing: the shards ran different methods");
      const nlohmann::json& sr = s.j["results"][method];
      for (const auto& f : sr["frames"]) r["frames"].push_back(f);
      render_seconds += sr.value("render_seconds", 0.0);
      // The first strictly worse pair wins, as in one run over the frames.
      if (sr.contains("popping") && !sr["popping"]["where"].is_null() &&
          (pop.is_null() || sr["popping"]["score"].get<double>() > pop["score"].get<double>()))
        pop = sr["popping"];
    }
    if (metrics.count("popping")) r["popping"] = pop.is_null() ? nlohmann::json{{"score", 0.0}, {"where", nullptr}} : pop;
    std::map<std::string, std::pair<double, int>> temporal;
    for (const auto& f : r["frames"])
      if (f.contains("flip") && f["flip"].contains("temporal"))
        for (auto t = f["flip"]["temporal"].begin(); t != f["flip"]["temporal"].end(); ++t) {
          temporal[t.key()].first += t.value().get<double>();
          temporal[t.key()].second += 1;
        }
    if (!temporal.empty()) {
      nlohmann::json t = nlohmann::json::object();
      for (const auto& [gap, sum] : temporal) t[gap] = sum.first / sum.second;
      r["flip"] = {{"temporal", t}};
    }
    r["render_seconds"] = render_seconds;
    m["results"][method] = r;
  }
  return m;
}

}  // namespace sbv
