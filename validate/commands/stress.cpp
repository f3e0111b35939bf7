// sbv stress: the numerical stress table of the exact reference (trace/stress.h): every row, its worst error and its bound, then the same
// row under its planted fault, which must exceed the bound; failure if a row exceeds its bound or its fault goes unseen.
#include <sbv/trace/stress.h>

#include <iostream>

#include "cli_common.h"
#include <sbv/util/atomic_file.h>

namespace sbv::cli {
namespace {

// `scenes`: also write each row's glTF file there.
struct Args {
  bool json = false;
  std::string scenes;
};

class Stress final : public Command {
 public:
  void add_options(CLI::App& cmd) override {
    cmd.add_flag("--json", a.json, "Print JSON rows instead of the table");
    cmd.add_option("--scenes", a.scenes, "Also write each row's glTF file into this existing folder (for `sbv reference`)")
        ->check(CLI::ExistingDirectory);
  }
  Outcome run(const Context& /*ctx*/, const std::string& /*out*/) override {
    nlohmann::json rows = nlohmann::json::array();
    bool ok = true;
    if (!a.scenes.empty()) {
      for (size_t i = 0; i < sbv::kStressCaseCount; ++i) {
        std::string name = sbv::kStressCases[i].name;
        for (char& ch : name)
          if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '-';
        sbv::write_file_atomic(a.scenes + "/" + name + ".gltf", sbv::kStressCases[i].scene());
      }
    }
    if (!a.json)
      std::printf("%-22s %10s %9s %7s  %-19s %10s  %s\n", "case", "worst", "bound", "samples", "planted fault", "its worst", "compared");
    for (size_t i = 0; i < sbv::kStressCaseCount; ++i) {
      const sbv::StressCase& c = sbv::kStressCases[i];
      const sbv::StressResult r = c.run(sbv::Fault::none);
      const sbv::StressResult f = c.run(c.fault);
      const bool pass = r.worst <= c.bound, caught = f.worst > c.bound;
      ok &= pass && caught;
      rows.push_back({{"case", c.name},
                      {"worst", r.worst},
                      {"bound", c.bound},
                      {"samples", r.samples},
                      {"what", c.what},
                      {"pass", pass},
                      {"fault", sbv::to_string(c.fault)},
                      {"fault_worst", f.worst},
                      {"fault_caught", caught}});
      if (!a.json)
        std::printf("%-22s %10.3g %9.3g %7zu  %-19s %10.3g  %s%s%s\n", c.name, r.worst, c.bound, r.samples, sbv::to_string(c.fault),
                    f.worst, c.what, pass ? "" : "  EXCEEDED", caught ? "" : "  FAULT NOT CAUGHT");
    }
    if (a.json) std::printf("%s\n", rows.dump(1).c_str());
    return ok ? Outcome::ok : Outcome::failure;
  }

 private:
  Args a;
};

}  // namespace

std::unique_ptr<Command> make_stress() { return std::make_unique<Stress>(); }

}  // namespace sbv::cli
