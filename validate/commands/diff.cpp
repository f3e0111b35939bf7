// sbv diff A B: two runs' headline values side by side, regressions
// flagged (app/baseline.h: diff_results).
#include <sbv/app/baseline.h>

#include <cmath>
#include <iostream>

#include "cli_common.h"
#include <sbv/util/json_read.h>

namespace sbv::cli {
namespace {

struct Args {
  std::string a, b, margin, format = "text";
  bool all = false;
};

std::string num(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.4g", v);
  return s;
}

// The change, relative where A is not 0.
std::string change(const nlohmann::json& r) {
  const double a = r["a"], c = r["change"];
  std::string s = (c > 0 ? "+" : "") + num(c);
  if (a != 0) s += " (" + std::string(c > 0 ? "+" : "") + num(100.0 * c / std::fabs(a)) + " %)";
  return s;
}

class Diff final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("a", a.a, "The earlier run: its results.json or --out folder")->required();
    cmd.add_option("b", a.b, "The later run: its results.json or --out folder")->required();
    cmd.add_option("--margin", a.margin,
                   "How much worse B may be before it regressed, as sbv baseline bounds A: rel=R,abs=A,ulps=U (default rel=0.1,abs=1e-7,ulps=16)");
    cmd.add_option("--format", a.format, "text (default), markdown (a table for pull-request comments) or json")
        ->check(CLI::IsMember({"text", "markdown", "json"}));
    cmd.add_flag("--all", a.all, "List every value, not only those that regressed or improved");
  }
  Outputs outputs() const override { return {"", {}, {}}; }
  Outcome run(const Context& /*ctx*/, const std::string& /*out*/) override {
    const BaselineMargin margin = a.margin.empty() ? BaselineMargin{} : parse_margin(a.margin);
    const nlohmann::json d = diff_results(read_json_file(results_file(a.a)), read_json_file(results_file(a.b)), margin);
    const int regressed = d["summary"]["regressed"], improved = d["summary"]["improved"];
    if (a.format == "json") {
      std::cout << d.dump(2) << "\n";
    } else {
      const bool md = a.format == "markdown";
      if (md) std::cout << "| method | metric | " << a.a << " | " << a.b << " | change | |\n|---|---|---:|---:|---:|---|\n";
      for (const auto& r : d["rows"]) {
        const std::string st = r["status"];
        if (!a.all && st == "held") continue;
        const std::string mark = st == "regressed" ? "REGRESSED" : st == "improved" ? "improved" : "";
        if (md)
          std::cout << "| " << r["method"].get<std::string>() << " | `" << r["metric"].get<std::string>() << "` | " << num(r["a"]) << " | "
                    << num(r["b"]) << " | " << change(r) << " | " << (st == "regressed" ? "**regressed**" : mark) << " |\n";
        else
          std::printf("%-10s %-18s %-26s %11s -> %-11s %s\n", mark.c_str(), r["method"].get<std::string>().c_str(),
                      r["metric"].get<std::string>().c_str(), num(r["a"]).c_str(), num(r["b"]).c_str(), change(r).c_str());
      }
      for (const auto& o : d["only_in_one"])
        std::printf("%sonly in %s: %s %s\n", md ? "\n" : "", o["in"] == "a" ? a.a.c_str() : a.b.c_str(), o["method"].get<std::string>().c_str(),
                    o["metric"].get<std::string>().c_str());
      for (const auto& o : d["option_differences"]) std::printf("%sWARN  the runs differ: %s\n", md ? "\n" : "", o.get<std::string>().c_str());
      std::printf("%s%zu values compared: %d regressed, %d improved (margin: a baseline of A's bounds)\n", md ? "\n" : "",
                  d["rows"].size(), regressed, improved);
    }
    if (regressed) return Outcome::failure;
    return d["option_differences"].empty() && d["only_in_one"].empty() ? Outcome::ok : Outcome::warning;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_diff() { return std::make_unique<Diff>(); }

}  // namespace sbv::cli
