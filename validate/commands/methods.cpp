// sbv methods: the method table (splat/method.h) as text, docs/commands.md's Markdown table, or JSON.
#include <iostream>

#include "cli_common.h"
#include <sbv/splat/method.h>

namespace sbv::cli {
namespace {

struct Args {
  std::string format = "text";
};

class Methods final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_option("--format", a.format, "text (default), markdown (the README's table) or json")
        ->check(CLI::IsMember({"text", "markdown", "json"}));
  }
  Outcome run(const Context& /*ctx*/, const std::string& /*out*/) override {
    if (a.format == "json") {
      nlohmann::json rows = nlohmann::json::array();
      for (const sbv::SplatMethodInfo& m : sbv::splat_methods()) {
        nlohmann::json absent = nlohmann::json::object();
        for (const sbv::AbsentStage& a : m.absent)
          if (a.stage) absent[a.stage] = a.note;
        rows.push_back({{"name", m.name},
                        {"quad", sbv::to_string(m.quad)},
                        {"interval", m.has_interval},
                        {"coverage", m.coverage},
                        {"help", m.help},
                        {"source", m.source},
                        {"expected_error", m.expected},
                        {"absent_budget_stages", absent}});
      }
      std::printf("%s\n", rows.dump(1).c_str());
    } else if (a.format == "markdown") {
      auto cell = [](const char* s) {  // a table cell: '|' escaped
        std::string o;
        for (const char* c = s; *c; ++c) o += *c == '|' ? std::string("\\|") : std::string(1, *c);
        return o;
      };
      std::printf("| method | quad | coverage | Δs | per fragment | source | expected to get wrong |\n|---|---|---|---|---|---|---|\n");
      for (const sbv::SplatMethodInfo& m : sbv::splat_methods())
        std::printf("| `%s` | %s | %s | %s | %s | %s | %s |\n", m.name, sbv::to_string(m.quad), cell(m.coverage).c_str(),
                    m.has_interval ? "clipped interval" : "full chord", cell(m.help).c_str(), cell(m.source).c_str(),
                    cell(m.expected).c_str());
    } else {
      for (const sbv::SplatMethodInfo& m : sbv::splat_methods())
        std::printf("%-18s %s\n%-18s quad: %s; coverage: %s; %s\n%-18s source: %s\n%-18s expected error: %s\n", m.name, m.help, "",
                    sbv::to_string(m.quad), m.coverage, m.has_interval ? "clipped interval" : "full chord", "", m.source, "", m.expected);
    }
    return Outcome::ok;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_methods() { return std::make_unique<Methods>(); }

}  // namespace sbv::cli
