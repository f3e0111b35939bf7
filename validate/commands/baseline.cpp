// sbv baseline: thresholds from a run's results.json (app/baseline.h).
#include <sbv/app/baseline.h>

#include <ctime>
#include <filesystem>
#include <iostream>

#include <sbv/app/validation.h>
#include "cli_common.h"
#include <sbv/util/atomic_file.h>
#include <sbv/util/json_read.h>

namespace sbv::cli {
namespace {

struct Args {
  std::string results, out, margin;
  bool update = false;
};

std::string today_utc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char b[16];
  std::strftime(b, sizeof b, "%Y-%m-%d", &tm);
  return b;
}

class Baseline final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("results", a.results, "A results.json of sbv validate or sbv check, or the --out folder holding it")->required();
    cmd.add_option("--out", a.out, "The thresholds file to write")->required();
    cmd.add_option("--margin", a.margin,
                   "How far each bound lies beyond the measured value v: v + max(rel |v|, abs, ulps x float32 ulp(v)); "
                   "default rel=0.1,abs=1e-7,ulps=16 (PSNR, where higher is better: v minus that)");
    cmd.add_flag("--update", a.update,
                 "--out exists: replace its baseline gates (reason \"baseline of ...\") and keep the hand-written ones, "
                 "which also take the place of a generated gate on the same metric and method");
  }
  Outputs outputs() const override { return {"", {results_file(a.results)}, {{"--out", a.out}}}; }
  Outcome run(const Context& /*ctx*/, const std::string& /*out*/) override {
    const BaselineMargin margin = a.margin.empty() ? BaselineMargin{} : parse_margin(a.margin);
    const std::string path = results_file(a.results);
    const nlohmann::json results = read_json_file(path);
    nlohmann::json previous = nullptr;
    const bool exists = std::filesystem::exists(a.out);
    if (exists && !a.update)
      throw Error({"", "out"}, a.out + " exists: --update replaces its baseline gates and keeps the hand-written ones");
    if (a.update && exists) {
      const bool check = results.contains("results") && results["results"].contains("candidate");
      load_thresholds(a.out, check ? check_gate_catalog() : validate_gate_catalog());  // refuses a bad file, located
      previous = read_json_file(a.out);
    }
    const nlohmann::json doc = make_baseline(results, margin, today_utc(), previous);
    write_file_atomic(a.out, thresholds_text(doc));
    size_t generated = 0;
    for (const auto& t : doc["thresholds"]) generated += t.value("reason", "").rfind(baseline_reason_prefix(), 0) == 0;
    std::printf("%s: %zu gates, %zu from %s, %zu kept as written\n", a.out.c_str(), doc["thresholds"].size(), generated, path.c_str(),
                doc["thresholds"].size() - generated);
    return Outcome::ok;
  }

 private:
  // One gate per line, as the bundled thresholds files are written.
  static std::string thresholds_text(const nlohmann::json& doc) {
    std::string s = "{\n  \"version\": 1,\n  \"run\": " + doc["run"].dump() + ",\n  \"thresholds\": [\n";
    for (size_t i = 0; i < doc["thresholds"].size(); ++i)
      s += "    " + doc["thresholds"][i].dump() + (i + 1 < doc["thresholds"].size() ? ",\n" : "\n");
    return s + "  ]\n}\n";
  }
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_baseline() { return std::make_unique<Baseline>(); }

}  // namespace sbv::cli
