// sbv merge: the results of validate --shard runs joined into one (app/merge.h).
#include <sbv/app/merge.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include <sbv/app/validation.h>
#include "cli_common.h"
#include <sbv/util/json_path.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/json_read.h>

namespace sbv::cli {
namespace {

struct Args {
  std::vector<std::string> inputs;
  std::string thresholds;
  std::vector<std::string> gates;  // --gate
  std::string out;
  ReportArgs report;
};

class Merge final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("results", a.inputs, "The shards' results.json files (every shard of one run, any order)")
        ->required()
        ->check(CLI::ExistingFile);
    cmd.add_option("--thresholds", a.thresholds, "Thresholds file (JSON, docs/commands.md, Thresholds), evaluated on the merged results");
    add_gate_option(cmd, &a.gates);
    add_report_files(cmd, &a.report);
    cmd.add_flag("--embed", a.report.embed, "report.html with its images inlined: one self-contained file");
    cmd.add_flag("--json", a.report.json, "Print a JSON summary on stdout");
    cmd.add_option("--out", a.out, "Output folder (created if missing)")->required();
  }
  Outputs outputs() const override {
    std::vector<std::string> inputs = a.inputs;
    inputs.push_back(a.thresholds);
    return {a.out, inputs, report_files(a.report)};
  }
  Outcome run(const Context& ctx, const std::string& out) override {
    const sbv::ThresholdsFile thresholds = with_gates(thresholds_of(a.thresholds, sbv::validate_gate_catalog()), a.gates, sbv::validate_gate_catalog());
    std::vector<sbv::ShardFile> shards;
    for (const std::string& p : a.inputs) shards.push_back(sbv::read_shard(p));
    nlohmann::json merged = sbv::merge_shards(shards);
    merged["provenance"]["thresholds"] =
        a.thresholds.empty() ? nlohmann::json(nullptr) : sbv::file_provenance(a.thresholds, sbv::JsonLimits{}.max_bytes);
    // Fraction gates read per-pixel counts that a shard computes only for the
    // thresholds it was given: shards run without this file cannot be gated
    // by it (every fraction gate would read "not computed").
    if (!sbv::fraction_requests(thresholds).empty())
      for (const sbv::ShardFile& s : shards) {
        const nlohmann::json& t = s.j["provenance"].value("thresholds", nlohmann::json(nullptr));
        if (!t.is_object() || t.value("hash", "") != merged["provenance"]["thresholds"]["hash"])
          throw sbv::Error({"", "--thresholds"}, "its fraction gates need the per-pixel counts each shard computes for them, and " +
                                                     s.path + " was run " +
                                                     (t.is_object() ? "with other thresholds" : "without thresholds") +
                                                     ": run every validate --shard with --thresholds " + a.thresholds);
      }
    // The pictures are the first frame's: shard 1's, copied beside the results.
    const sbv::ShardFile& first =
        *std::min_element(shards.begin(), shards.end(), [](const sbv::ShardFile& x, const sbv::ShardFile& y) { return x.index < y.index; });
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(first.path).parent_path();
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name == "results.json" || name == "report.html" || name.rfind(".", 0) == 0) continue;
      fs::copy(e.path(), fs::path(out) / name, fs::copy_options::recursive | fs::copy_options::overwrite_existing, ec);
      if (ec)
        throw sbv::Error({out + "/" + name, ""}, "cannot copy from " + e.path().string() + ": " + ec.message(), sbv::ErrorKind::output);
    }
    // A method's worst popping pair or worst frame may be another shard's:
    // their pictures from the shard that holds that frame.
    for (auto it = merged["results"].begin(); it != merged["results"].end(); ++it)
      for (const HeldPictures& held : held_pictures()) {
        nlohmann::json* group = it.value().contains(held.group) ? &it.value()[held.group] : nullptr;
        if (!group || !group->contains("pictures")) continue;
        // The names are sbv's own, whatever a shard file says: no path from
        // a results file reaches the file system.
        if (!sbv::find_splat_method(it.key()))
          throw sbv::Error({first.path, "/results/" + it.key()}, "is not a method of this sbv", sbv::ErrorKind::input);
        const nlohmann::json canonical = held.names(it.key());
        (*group)["pictures"] = canonical;
        const std::string locator = std::string(held.group) + "." + held.locator;
        for (const sbv::ShardFile& s : shards) {
          const nlohmann::json* where = sbv::json_at(s.j["results"][it.key()], locator);
          if (!where || *where != (*group)[held.locator] || &s == &first) continue;
          for (const auto& file : canonical) {
            const std::string rel = file.get<std::string>();
            fs::copy_file(fs::path(s.path).parent_path() / rel, fs::path(out) / rel, fs::copy_options::overwrite_existing, ec);
            if (ec) throw sbv::Error({out + "/" + rel, ""}, "cannot copy from " + s.path + "'s folder: " + ec.message(), sbv::ErrorKind::output);
          }
          break;
        }
      }
    std::vector<sbv::SplatMethod> methods;
    for (const auto& name : merged["options"]["methods"])
      if (const sbv::SplatMethod sm = sbv::find_splat_method(name.get<std::string>())) methods.push_back(sm);
    std::fprintf(stderr, "merge: %zu shards, %zu frames, %zu methods\n", shards.size(), merged["times"].size(), methods.size());
    print_summary(merged, methods, a.report.json ? stderr : stdout);
    return finish_run(ctx, merged, thresholds, out, a.out, a.report);
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_merge() { return std::make_unique<Merge>(); }

}  // namespace sbv::cli
