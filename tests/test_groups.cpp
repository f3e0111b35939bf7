// A metric group is one file and one row (app/validation.h: MetricGroup).
// This file adds a group that exists only here, "peak": the largest
// |alpha error| of each frame, and the worst frame of the run. Its compute,
// its merge, its report section, its part of the schema and its gate
// paths are its row; given a table holding the row,
// the pipeline measures it, `merge` joins its shards, the report shows it
// and thresholds may gate on it, with no other file touched. The controls: without the row
// nothing measures, merges or gates it.
#include <sbv/app/gates.h>
#include <sbv/app/merge.h>
#include <sbv/app/pipeline.h>
#include "html_report.h"
#include <sbv/scene/gltf_load.h>
#include "shard_util.h"
#include "test_util.h"
#include <sbv/util/version.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

namespace sbv {
namespace {

double peak_alpha_error(const ChannelImage& img, const ChannelImage& ref) {
  double m = 0;
  const int a = img.channel("A"), ra = ref.channel("A");
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) m = std::max(m, std::abs(double(img.at(x, y, a)) - double(ref.at(x, y, ra))));
  return m;
}

void peak_frame(MethodFrame& m, Sequence&, nlohmann::json& fj) { fj["peak"] = {{"alpha", peak_alpha_error(m.img, m.frame.ref)}}; }

// The worst frame of those in `method_results` (a run's, or merged shards').
void peak_worst(nlohmann::json& method_results) {
  double worst = 0;
  for (const auto& f : method_results["frames"]) worst = std::max(worst, f["peak"]["alpha"].get<double>());
  method_results["peak"] = {{"worst", worst}};
}
void peak_sequence(const Sequence&, nlohmann::json& mj) { peak_worst(mj); }
void peak_merge(const std::vector<const nlohmann::json*>&, nlohmann::json& merged) { peak_worst(merged); }

std::string peak_report(const nlohmann::json& r) {
  std::string h = "<h2 id=\"peak\">Peak alpha error</h2>\n";
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it)
    if (it.value().contains("peak")) h += "<p>" + it.key() + ": " + it.value()["peak"]["worst"].dump() + "</p>\n";
  return h;
}

const MetricGroup kPeak = {"peak",     "largest |alpha error| per frame, and the run's worst",
                           1,          0,
                           false,      nullptr,
                           peak_frame, peak_sequence,
                           peak_merge, {{"peak", "peak.alpha", false}},
                           {},         {"peak.alpha", "peak.worst"},
                           false,      peak_report,
                           R"({"type": "object", "required": ["alpha"], "properties": {"alpha": {"type": "number", "minimum": 0}}})",
                           R"({"type": "object", "required": ["worst"], "properties": {"worst": {"type": "number", "minimum": 0}}})"};

std::vector<MetricGroup> with_peak() {
  std::vector<MetricGroup> t = metric_groups();
  t.push_back(kPeak);
  return t;
}

ValidateOptions flythrough_options(const std::vector<MetricGroup>* groups) {
  ValidateOptions opt;
  opt.width = opt.height = 24;
  opt.methods = {find_splat_method("planar")};
  opt.metrics = {"pixel", "peak"};
  opt.groups = groups;
  opt.times.clear();
  for (int i = 0; i < 4; ++i) opt.times.push_back(1.5 + 0.04 * i);
  return opt;
}

TEST(MetricGroups, AGroupOfATestIsOneFileAndOneRow) {
  const Scene scene = load_gltf(test::source_path("scenes/flythrough/flythrough.gltf"));
  const std::vector<MetricGroup> table = with_peak();
  const ValidateOutput out = run_validation(scene, flythrough_options(&table));
  const nlohmann::json& r = out.results;
  ASSERT_NE(std::find(r["metrics"].begin(), r["metrics"].end(), "peak"), r["metrics"].end());

  // Its compute: each frame's figure; the first frame's equals the peak
  // error of the pictures the run hands back.
  const nlohmann::json& planar = r["results"]["planar"];
  ASSERT_EQ(planar["frames"].size(), 4u);
  EXPECT_EQ(planar["frames"][0]["peak"]["alpha"].get<double>(), peak_alpha_error(out.images.at("planar").render, out.reference));
  double worst = 0;
  for (const auto& f : planar["frames"]) worst = std::max(worst, f["peak"]["alpha"].get<double>());
  EXPECT_GT(worst, 0.01);  // planar billboards are visibly wrong on the flythrough
  EXPECT_EQ(planar["peak"]["worst"].get<double>(), worst);

  // Its merge: two shards joined equal the whole run.
  const nlohmann::json merged = merged_shards(scene, flythrough_options(&table), 2, false, table);
  EXPECT_EQ(merged["results"]["planar"]["peak"], planar["peak"]);
  // Control: the table without the row cannot join these shards (it
  // refuses their list of groups rather than drop one).
  EXPECT_THROW(merged_shards(scene, flythrough_options(&table), 2, false, metric_groups()), Error);

  // Its gate paths: thresholds may name them, and they hold or fail.
  const GateCatalog catalog = validate_gate_catalog(table);
  auto gate = [&](double bound) {
    const std::string path = test::write_temp(
        "peak_gate.json", R"({"thresholds": [{"metric": "peak.worst", "method": "planar", "bound": )" + std::to_string(bound) + R"(, "reason": "r"}]})");
    return summarize(evaluate_gates(r, load_thresholds(path, catalog)));
  };
  EXPECT_EQ(gate(2 * worst).held, 1);
  EXPECT_EQ(gate(worst / 2).failed, 1);
  // Control: the default catalog does not know the path.
  const std::string path = test::write_temp("peak_gate.json", R"({"thresholds": [{"metric": "peak.worst", "method": "planar", "bound": 1, "reason": "r"}]})");
  EXPECT_THROW(load_thresholds(path, validate_gate_catalog()), Error);

  // Its report section: on the page made with the table's sections.
  EXPECT_NE(html_report(r, {}, report_sections(table)).find("<h2 id=\"peak\">"), std::string::npos);
  EXPECT_EQ(html_report(r, {}, report_sections()).find("<h2 id=\"peak\">"), std::string::npos);

  // Its part of the schema: in the schema the table makes, and not in the
  // default one.
  std::ifstream in(test::source_path("report/schemas/results.schema.json"));
  const nlohmann::ordered_json base = nlohmann::ordered_json::parse(in);
  const nlohmann::ordered_json schema = results_schema(base, table);
  EXPECT_EQ(schema["definitions"]["frame"]["properties"]["peak"]["required"][0], "alpha");
  EXPECT_EQ(schema["definitions"]["method"]["properties"]["peak"]["required"][0], "worst");
  EXPECT_EQ(schema["properties"]["metrics"]["items"]["enum"].back(), "peak");
  EXPECT_FALSE(results_schema(base)["definitions"]["frame"]["properties"].contains("peak"));

  // Control: a run on the default table does not measure it.
  const nlohmann::json plain = run_validation(scene, flythrough_options(nullptr)).results;
  EXPECT_FALSE(plain["results"]["planar"]["frames"][0].contains("peak"));
}

}  // namespace
}  // namespace sbv
