#include <sbv/app/merge.h>

#include <algorithm>
#include <map>
#include <set>

#include <sbv/app/validation.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/util/json_read.h>

namespace sbv {

namespace {

// Every field a merge reads, with its type: a shard is refused here,
// located, rather than met as a library exception mid-merge.
void check_shard_fields(const ShardFile& s) {
  const std::string& f = s.path;
  const nlohmann::json& j = s.j;
  json_int(json_pointer_at(j, f, "/shard/index"), f, "/shard/index");
  json_int(json_pointer_at(j, f, "/shard/count"), f, "/shard/count");
  for (const char* k : {"/shard/frames", "/shard/warmup_times", "/shard/all_times", "/times", "/options/times"}) {
    const nlohmann::json& a = json_array(json_pointer_at(j, f, k), f, k);
    for (size_t i = 0; i < a.size(); ++i) json_number(a[i], f, std::string(k) + "/" + std::to_string(i));
  }
  if (j["shard"]["frames"].size() != 2) throw Error({f, "/shard/frames"}, "expected [first, end]");
  json_object(json_pointer_at(j, f, "/options"), f, "/options");
  const nlohmann::json& metrics = json_array(json_pointer_at(j, f, "/options/metrics"), f, "/options/metrics");
  for (size_t i = 0; i < metrics.size(); ++i) json_string(metrics[i], f, "/options/metrics/" + std::to_string(i));
  const nlohmann::json& methods = json_array(json_pointer_at(j, f, "/options/methods"), f, "/options/methods");
  for (size_t i = 0; i < methods.size(); ++i) json_string(methods[i], f, "/options/methods/" + std::to_string(i));
  json_number(json_pointer_at(j, f, "/reference/seconds"), f, "/reference/seconds");
  const nlohmann::json& rf = json_array(json_pointer_at(j, f, "/reference/frames"), f, "/reference/frames");
  if (rf.size() != j["times"].size())
    throw Error({f, "/reference/frames"}, "holds " + std::to_string(rf.size()) + " frames, /times " + std::to_string(j["times"].size()));
  if (j["reference"].contains("cache")) {
    json_int(json_pointer_at(j, f, "/reference/cache/hits"), f, "/reference/cache/hits");
    json_int(json_pointer_at(j, f, "/reference/cache/misses"), f, "/reference/cache/misses");
  }
  const nlohmann::json& results = json_object(json_pointer_at(j, f, "/results"), f, "/results");
  for (auto it = results.begin(); it != results.end(); ++it) {
    const std::string m = json_pointer_append("/results", it.key());
    json_object(it.value(), f, m);
    const nlohmann::json& frames = json_array(json_pointer_at(j, f, m + "/frames"), f, m + "/frames");
    if (frames.size() != j["times"].size())
      throw Error({f, m + "/frames"}, "holds " + std::to_string(frames.size()) + " frames, /times " + std::to_string(j["times"].size()));
    for (size_t i = 0; i < frames.size(); ++i) {
      const std::string fp = m + "/frames/" + std::to_string(i);
      json_object(frames[i], f, fp);
      for (const char* kind : {"temporal", "temporal_warped", "temporal_warped_min"})
        if (frames[i].contains("flip") && frames[i]["flip"].contains(kind)) {
          const std::string kp = fp + "/flip/" + kind;
          const nlohmann::json& t = json_object(frames[i]["flip"][kind], f, kp);
          for (auto g = t.begin(); g != t.end(); ++g) json_number(g.value(), f, json_pointer_append(kp, g.key()));
        }
    }
    if (it.value().contains("render_seconds")) json_number(it.value()["render_seconds"], f, m + "/render_seconds");
    if (it.value().contains("popping")) {
      json_number(json_pointer_at(j, f, m + "/popping/score"), f, m + "/popping/score");
      json_pointer_at(j, f, m + "/popping/where");
    }
  }
  const nlohmann::json& prov = json_object(json_pointer_at(j, f, "/provenance"), f, "/provenance");
  json_string(json_pointer_at(prov, f, "/build"), f, "/provenance/build");
  json_string(json_pointer_at(prov, f, "/scene/hash"), f, "/provenance/scene/hash");
  json_string(json_pointer_at(prov, f, "/options/hash"), f, "/provenance/options/hash");
}

}  // namespace

ShardFile read_shard(const std::string& path) {
  ShardFile s{path, read_json_file(path), 0};
  if (!s.j.is_object()) throw Error({path, ""}, "expected a results.json object");
  if (s.j.value("schema", "") != "sbv-results/1")
    throw Error({path, "/schema"}, "expected \"sbv-results/1\" (a results.json of sbv validate)");
  if (!s.j.contains("shard") || !s.j["shard"].is_object())
    throw Error({path, "/shard"}, "missing: not the results of a sharded run (sbv validate --shard K/N)");
  check_shard_fields(s);
  s.index = s.j["shard"]["index"].get<int>();
  return s;
}

namespace {

// One run's shards, sorted by index: the same count, options, scene, build
// and frames, every index once.
void check_shard_set(const std::vector<ShardFile>& shards) {
  const ShardFile& s0 = shards.front();
  const int count = s0.j["shard"]["count"].get<int>();
  for (size_t i = 0; i < shards.size(); ++i) {
    const ShardFile& s = shards[i];
    if (s.j["shard"]["count"].get<int>() != count)
      throw Error({s.path, "/shard/count"}, "differs from " + s0.path + "'s " + std::to_string(count) + ": shards of different runs");
    if (s.index != int(i) + 1)
      throw Error({s.path, "/shard/index"}, s.index == int(i)
                                                ? "shard " + std::to_string(s.index) + " given twice"
                                                : "shard " + std::to_string(i + 1) + " of " + std::to_string(count) + " is missing");
    nlohmann::json a = s.j["options"], b = s0.j["options"];
    a.erase("times");
    b.erase("times");
    a.erase("metrics");  // checked below: a one-frame first shard runs no popping
    b.erase("metrics");
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key()) || a[it.key()] != it.value())
        throw Error({s.path, "/options/" + it.key()},
                    "differs from " + s0.path + "'s (" + it.value().dump() + "): shards of different runs");
    if (s.j["scene"] != s0.j["scene"]) throw Error({s.path, "/scene"}, "differs from " + s0.path + "'s");
    if (s.j.value("sbv_version", "") != s0.j.value("sbv_version", ""))
      throw Error({s.path, "/sbv_version"}, "differs from " + s0.path + "'s: every shard must come from one sbv");
    // What the results came from: one build, one scene's bytes, one set of
    // image options; and one run's frames.
    for (const char* p : {"/provenance/build", "/provenance/scene/hash", "/provenance/options/hash"}) {
      const nlohmann::json& here = s.j.at(nlohmann::json::json_pointer(p));
      const nlohmann::json& there = s0.j.at(nlohmann::json::json_pointer(p));
      if (here != there)
        throw Error({s.path, p}, "is " + here.dump() + ", " + s0.path + " has " + there.dump() + ": shards of different runs" +
                                     (std::string(p) == "/provenance/scene/hash" ? " (the scene or a file it names changed)" : ""));
    }
    if (s.j["shard"]["all_times"] != s0.j["shard"]["all_times"])
      throw Error({s.path, "/shard/all_times"}, "differs from " + s0.path + "'s: shards of runs over different --frames");
  }
  if (int(shards.size()) != count)
    throw Error({s0.path, "/shard/count"}, std::to_string(count) + " shards, " + std::to_string(shards.size()) + " given");
}

// Each shard's frames are its part of the run's, in order, and together
// they are every frame once.
void check_shard_frames(const std::vector<ShardFile>& shards) {
  const ShardFile& s0 = shards.front();
  const nlohmann::json& all = s0.j["shard"]["all_times"];
  size_t next = 0;
  for (const ShardFile& s : shards) {
    const nlohmann::json& fr = s.j["shard"]["frames"];
    const double first = fr[0].get<double>(), end = fr[1].get<double>();
    if (first != double(next) || end <= first || end > double(all.size()))
      throw Error({s.path, "/shard/frames"},
                  "is " + fr.dump() + ", expected to start at frame " + std::to_string(next) + " of " + std::to_string(all.size()));
    const nlohmann::json& times = s.j["times"];
    if (times.size() != size_t(end - first))
      throw Error({s.path, "/times"}, "holds " + std::to_string(times.size()) + " times for frames " + fr.dump());
    for (size_t i = 0; i < times.size(); ++i)
      if (times[i] != all[next + i])
        throw Error({s.path, "/times/" + std::to_string(i)},
                    "is " + times[i].dump() + ", the run's frame " + std::to_string(next + i) + " is at " + all[next + i].dump());
    next = size_t(end);
  }
  if (next != all.size())
    throw Error({shards.back().path, "/shard/frames"},
                "the shards end at frame " + std::to_string(next) + " of " + std::to_string(all.size()));
}

// The reference's bounds: the largest over the shards' frames, the
// unbounded pixels summed.
nlohmann::json merge_bounds(const std::vector<ShardFile>& shards) {
  nlohmann::json bounds = nlohmann::json::object();
  for (const ShardFile& s : shards) {
    if (const nlohmann::json* b = s.j["reference"].contains("bounds") ? &s.j["reference"]["bounds"] : nullptr) {
      for (auto it = b->begin(); it != b->end(); ++it) {
        const std::string p = json_pointer_append("/reference/bounds", it.key());
        const double mx = json_number(json_pointer_at(s.j, s.path, p + "/max"), s.path, p + "/max");
        const uint64_t un = uint64_t(json_number(json_pointer_at(s.j, s.path, p + "/unbounded_pixels"), s.path, p + "/unbounded_pixels"));
        nlohmann::json& o = bounds[it.key()];
        if (o.is_null()) o = {{"max", 0.0}, {"unbounded_pixels", uint64_t(0)}};
        o["max"] = std::max(o["max"].get<double>(), mx);
        o["unbounded_pixels"] = o["unbounded_pixels"].get<uint64_t>() + un;
      }
    }
  }
  return bounds;
}

// The merged run's header, reference and metric groups; the methods'
// results are joined by merge_methods.
nlohmann::json merge_reference(const std::vector<ShardFile>& shards, const std::vector<MetricGroup>& groups,
                               std::set<std::string>* metrics_out) {
  const ShardFile& s0 = shards.front();
  nlohmann::json m = s0.j;
  for (const char* k : {"gates", "gate_summary", "pass", "run_differences", "command_line", "run", "shard"}) m.erase(k);
  nlohmann::json times = nlohmann::json::array(), ref_frames = nlohmann::json::array();
  double ref_seconds = 0, alpha_max = 0;
  bool alpha_known = true;  // shards before reference.alpha_max have none
  uint64_t hits = 0, misses = 0;
  nlohmann::json rejected = nlohmann::json::array();
  bool cached = false;
  std::set<std::string>& metrics = *metrics_out;
  const nlohmann::json bounds = merge_bounds(shards);
  for (const ShardFile& s : shards) {
    for (const auto& t : s.j["times"]) times.push_back(t);
    for (const auto& f : s.j["reference"]["frames"]) ref_frames.push_back(f);
    ref_seconds += s.j["reference"].value("seconds", 0.0);
    if (const auto a = s.j["reference"].find("alpha_max"); a != s.j["reference"].end() && a->is_number())
      alpha_max = std::max(alpha_max, a->get<double>());
    else
      alpha_known = false;
    if (s.j["reference"].contains("cache")) {
      cached = true;
      hits += s.j["reference"]["cache"].value("hits", uint64_t(0));
      misses += s.j["reference"]["cache"].value("misses", uint64_t(0));
      if (s.j["reference"]["cache"].contains("rejected") && s.j["reference"]["cache"]["rejected"].is_array())
        for (const auto& r : s.j["reference"]["cache"]["rejected"]) rejected.push_back(r);
    }
    for (const auto& g : s.j["options"]["metrics"]) metrics.insert(g.get<std::string>());
  }
  nlohmann::json metric_list = nlohmann::json::array();
  for (const MetricGroup& g : groups)
    if (metrics.count(g.name)) metric_list.push_back(g.name);
  // A shard may lack a group of the others only where its frames (with its
  // warm-up frames) are too few for it (a one-frame first shard: no popping).
  for (const ShardFile& s : shards) {
    const size_t frames = s.j["times"].size() + s.j["shard"].value("warmup_times", nlohmann::json::array()).size();
    nlohmann::json expected = nlohmann::json::array();
    for (const MetricGroup& g : groups)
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
  if (alpha_known) m["reference"]["alpha_max"] = alpha_max;
  if (!bounds.empty()) m["reference"]["bounds"] = bounds;
  if (cached) m["reference"]["cache"] = {{"hits", hits}, {"misses", misses}, {"rejected", rejected}};

  return m;
}

// Each method's frames in order, its render time summed, and each metric
// group's method-level results joined by its row (MetricGroup::merge).
void merge_methods(const std::vector<ShardFile>& shards, const std::vector<MetricGroup>& groups, const std::set<std::string>& metrics,
                   nlohmann::json& m) {
  const ShardFile& s0 = shards.front();
  for (auto it = s0.j["results"].begin(); it != s0.j["results"].end(); ++it) {
    const std::string method = it.key();
    nlohmann::json r = {{"frames", nlohmann::json::array()}};
    double render_seconds = 0;
    std::vector<const nlohmann::json*> shard_results;
    for (const ShardFile& s : shards) {
      if (!s.j["results"].contains(method)) throw Error({s.path, "/results/" + method}, "missing: the shards ran different methods");
      const nlohmann::json& sr = s.j["results"][method];
      for (const auto& f : sr["frames"]) r["frames"].push_back(f);
      render_seconds += sr.value("render_seconds", 0.0);
      shard_results.push_back(&sr);
    }
    // Each group joins its own method-level results (MetricGroup::merge).
    for (const MetricGroup& g : groups)
      if (g.merge && metrics.count(g.name)) g.merge(shard_results, r);
    r["render_seconds"] = render_seconds;
    m["results"][method] = r;
  }
}

}  // namespace

nlohmann::json merge_shards(std::vector<ShardFile> shards, const std::vector<MetricGroup>& groups) {
  for (const ShardFile& s : shards) check_shard_fields(s);
  std::sort(shards.begin(), shards.end(), [](const ShardFile& a, const ShardFile& b) { return a.index < b.index; });
  check_shard_set(shards);
  check_shard_frames(shards);
  std::set<std::string> metrics;
  nlohmann::json m = merge_reference(shards, groups, &metrics);
  merge_methods(shards, groups, metrics, m);
  m.erase("warnings");
  if (nlohmann::json w = run_warnings(m); !w.empty()) m["warnings"] = w;
  return m;
}

}  // namespace sbv
