// The budget metric group: the error budget that adds up (docs/design.md, "The error budget"). One file and
// one row: its compute, merge, console columns and gate paths are the row
// below; the table (metric_groups(), validation.cpp) lists it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <sbv/app/pipeline.h>
#include <sbv/util/html.h>
#include <sbv/util/json_path.h>

namespace sbv {
namespace {

double rmse_alpha(const ChannelImage& img, const ChannelImage& ref) { return finite_rmse(channel_error(img, "A", ref, "A")); }
double rmse_radiance(const ChannelImage& img, const ChannelImage& ref) { return finite_rmse(radiance_error(img, ref)); }

double alpha_mse(const ChannelImage& img, const ChannelImage& ref) {
  const double r = rmse_alpha(img, ref);
  return r * r;
}

// The budget that adds up: the alpha MSE split over the method's stages by
// Shapley values, each stage's average marginal reduction over every order
// in which the stages are made exact (all 2^k subsets rendered, k <= 7:
// the stages that can change alpha), plus what is left with every such
// stage exact (float rounding). The contributions and the residual sum to
// the total. `single` holds the alpha MSE of the one-stage renders the
// budget already made, by label.
nlohmann::json shapley_budget(MethodFrame& m, const std::map<std::string, double>& single, const ChannelImage& img) {
  const FrameRef& f = m.frame;
  const ChannelImage& ref = f.budget_ref();
  std::vector<const BudgetStage*> active;
  for (const BudgetStage& st : budget_stages())
    if ((!st.present || st.present(m.scene, m.so)) && st.make_exact && !st.radiance_only && !m.so.method->absent_note(st.label))
      active.push_back(&st);
  const int k = int(active.size());
  // moot[i]: the stages that make stage i moot (BudgetStage::moot_with).
  std::vector<size_t> moot(size_t(k), 0);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      if (active[size_t(i)]->moot_with && std::string(active[size_t(i)]->moot_with) == active[size_t(j)]->label)
        moot[size_t(i)] |= size_t(1) << j;
  std::vector<double> mse(size_t(1) << k);
  for (size_t mask = 0; mask < mse.size(); ++mask) {
    if (mask == 0) {
      mse[0] = alpha_mse(img, ref);
      continue;
    }
    // A set holding a moot stage renders the bits of the set without it,
    // a smaller mask, measured already.
    size_t needed = mask;
    for (int i = 0; i < k; ++i)
      if ((mask & (size_t(1) << i)) && (mask & moot[size_t(i)])) needed &= ~(size_t(1) << i);
    if (needed != mask) {
      mse[mask] = mse[needed];
      continue;
    }
    if ((mask & (mask - 1)) == 0) {  // one stage: rendered already, one at a time
      int i = 0;
      while (!(mask & (size_t(1) << i))) ++i;
      const auto it = single.find(active[size_t(i)]->label);
      if (it != single.end()) {
        mse[mask] = it->second;
        continue;
      }
    }
    SplatOptions o = m.so;
    for (int i = 0; i < k; ++i)
      if (mask & (size_t(1) << i)) active[size_t(i)]->make_exact(o, &f.budget_distance().data);
    mse[mask] = alpha_mse(m.render(o, f.budget.width, f.budget.height), ref);
  }
  // w(s) = s! (k - s - 1)! / k!
  auto weight = [&](int s) {
    double w = 1.0;
    for (int j = 1; j <= s; ++j) w *= double(j);
    for (int j = 1; j <= k - s - 1; ++j) w *= double(j);
    for (int j = 1; j <= k; ++j) w /= double(j);
    return w;
  };
  nlohmann::json contributions = nlohmann::json::array();
  const double total = mse[0], residual = mse.back();
  std::string top;
  double top_value = -inf;
  for (int i = 0; i < k; ++i) {
    double phi = 0;
    for (size_t mask = 0; mask < mse.size(); ++mask) {
      if (mask & (size_t(1) << i)) continue;
      int bits = 0;
      for (size_t b = mask; b; b >>= 1) bits += int(b & 1);
      phi += weight(bits) * (mse[mask] - mse[mask | (size_t(1) << i)]);
    }
    contributions.push_back({{"stage", active[size_t(i)]->label}, {"alpha_mse", phi}, {"fraction", total > 0 ? phi / total : 0.0}});
    if (phi > top_value) {
      top_value = phi;
      top = active[size_t(i)]->label;
    }
  }
  if (residual > top_value) top = "residual";
  return {{"measure", "alpha_mse"},
          {"total", total},
          {"stages", contributions},
          {"residual", residual},
          {"residual_fraction", total > 0 ? residual / total : 0.0},
          {"renders", mse.size() - 1},
          {"top", total > 0 ? nlohmann::json(top) : nlohmann::json(nullptr)}};
}

// Each stage of kBudgetStages made exact on its own, then all together, at
// the budget's size (the method's frame, or a render of its own).
void budget_frame(MethodFrame& m, Sequence&, nlohmann::json& fj) {
  const FrameRef& f = m.frame;
  const ChannelImage& ref = f.budget_ref();
  const int W = f.budget.width, H = f.budget.height;
  const ChannelImage own = f.budget_scaled() ? m.render(m.so, W, H) : ChannelImage();
  const ChannelImage& img = f.budget_scaled() ? own : m.img;
  const double total_a = rmse_alpha(img, ref), total_r = rmse_radiance(img, ref);
  nlohmann::json stages = nlohmann::json::array();
  std::map<std::string, double> single;  // alpha MSE of each one-stage render, for the Shapley split
  auto measured = [&](const char* label, const ChannelImage& e) {
    const double a = rmse_alpha(e, ref);
    single[label] = a * a;
    stages.push_back({{"stage", label},
                      {"alpha_rmse", a},
                      {"radiance_rmse", rmse_radiance(e, ref)},
                      {"share", total_a > 0 ? (total_a - a) / total_a : 0.0}});
  };
  // A stage the method does not have changes nothing: reported, not rendered.
  auto unchanged = [&](const char* label, const char* note) {
    stages.push_back({{"stage", label}, {"alpha_rmse", total_a}, {"radiance_rmse", total_r}, {"share", 0.0}, {"note", note}});
  };
  for (const BudgetStage& st : budget_stages()) {
    if (st.present && !st.present(m.scene, m.so)) continue;
    if (const char* note = m.so.method->absent_note(st.label))
      unchanged(st.label, note);
    else if (!st.make_exact)
      unchanged(st.label, st.note);
    else if (st.is_coverage_render && !f.budget_scaled())
      measured(st.label, m.coverage_render());
    else {
      SplatOptions o = m.so;
      st.make_exact(o, &f.budget_distance().data);
      measured(st.label, m.render(o, W, H));
    }
  }
  measured("all of the above", m.render(all_exact(m.so, &f.budget_distance().data), W, H));
  fj["budget"] = {{"size", {W, H}},
                  {"alpha_rmse", total_a},
                  {"radiance_rmse", total_r},
                  {"stages", stages},
                  {"reference_stages", f.reference_stages},
                  {"shapley", shapley_budget(m, single, img)}};
}

// Method-independent stages: the density model (article heuristic against
// the true linear falloff) and compositing (sorted blend of exact alphas
// against exact integration).
void budget_prepare(FrameRef& f) {
  const int W = f.budget.width, H = f.budget.height;
  if (f.budget_scaled()) {
    ReferenceOptions ro;
    ro.density = f.opt.density;
    ro.blend = true;  // the compositing stage
    f.budget_ref_ = render_reference(f.scene, f.opt.camera, f.t, W, H, ro, nullptr);
    f.budget_distance_ = channel_plane(f.budget_ref_, "distance");
  }
  const ChannelImage& ref = f.budget_ref();
  ReferenceOptions lin;
  lin.density = density_model("linear");
  lin.blend = false;
  ReferenceOptions art;
  art.density = density_model("article");
  const ChannelImage a = f.opt.density == density_model("article") ? ref : render_reference(f.scene, f.opt.camera, f.t, W, H, art, nullptr);
  const ChannelImage l = f.opt.density == density_model("linear") ? ref : render_reference(f.scene, f.opt.camera, f.t, W, H, lin, nullptr);
  f.reference_stages["size"] = {W, H};
  f.reference_stages["density_model"] = {{"alpha", to_json(error_stats(channel_error(a, "A", l, "A")))},
                                         {"tau", to_json(error_stats(channel_error(a, "tau", l, "tau")))}};
  f.reference_stages["compositing"] = {{"radiance", to_json(error_stats(radiance_error(ref, ref, "blend.")))}};
}

// The report's sections: the budget that adds up (first frame), each
// method's stages one at a time, the method-independent stages.
std::string budget_report(const nlohmann::json& r) {
  using html::esc;
  using html::num;
  std::string h;
  // The budget that adds up: one stacked bar per method (Shapley shares of
  // the alpha MSE, plus the residual), as inline SVG.
  {
    // A stage's colour is fixed by its row in budget_stages(), so that
    // coverage is the same colour in every report; the residual is grey.
    static const char* const kColours[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948",
                                           "#b07aa1", "#ff9da7", "#9c755f", "#1b9e77", "#d95f02", "#7570b3"};
    auto stage_colour = [](const std::string& stage) -> const char* {
      const auto& rows = budget_stages();
      for (size_t i = 0; i < rows.size(); ++i)
        if (stage == rows[i].label) return kColours[i % (sizeof kColours / sizeof *kColours)];
      return "#9a9a9a";
    };
    std::string bars;
    std::map<std::string, const char*> colour_of;  // the stages shown, for the legend
    int row = 0;
    for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
      const auto& sh = json_get(it.value()["frames"][0], "budget.shapley");
      if (sh.is_null()) continue;
      const double total = sh.value("total", 0.0);
      double x = 0;
      const int y = 22 * row++;
      bars += "<text x=\"0\" y=\"" + std::to_string(y + 14) + "\" font-size=\"12\">" + esc(it.key()) + "</text>";
      auto segment = [&](const std::string& stage, double value) {
        if (!(total > 0) || !(value > 0)) return;
        colour_of[stage] = stage_colour(stage);
        const double w = 400.0 * value / total;
        char rect[512];
        std::snprintf(rect, sizeof rect, "<rect x=\"%.2f\" y=\"%d\" width=\"%.2f\" height=\"16\" fill=\"%s\" data-stage=\"%s\"><title>",
                      140 + x, y + 2, w, colour_of[stage], esc(stage).c_str());
        bars += rect + esc(stage) + ": " + num(value / total) + "</title></rect>";
        x += w;
      };
      for (const auto& st : sh["stages"]) segment(st.value("stage", ""), st.value("alpha_mse", 0.0));
      segment("residual (float rounding)", sh.value("residual", 0.0));
      bars += "<text x=\"548\" y=\"" + std::to_string(y + 14) + "\" font-size=\"12\">MSE " + num(sh["total"]) + "</text>";
    }
    if (row > 0) {
      h += "<h2>Error budget that adds up (first frame)</h2>\n<p>Shapley shares of each method's &alpha; MSE: every stage's average "
           "reduction over all orders in which the stages are made exact; the shares and the residual sum to the total.</p>\n"
           "<svg id=\"budget-bars\" width=\"640\" height=\"" +
           std::to_string(22 * row + 4) + "\">" + bars + "</svg>\n<p>";
      for (const auto& [stage, c] : colour_of)
        h += "<span style=\"display:inline-block;width:10px;height:10px;background:" + std::string(c) + "\"></span> " +
             esc(stage) + " &nbsp; ";
      h += "</p>\n";
    }
  }
  // Error budget, one stage at a time.
  bool any_budget = false;
  for (auto it = r["results"].begin(); it != r["results"].end(); ++it) {
    const auto& b = json_get(it.value()["frames"][0], "budget");
    if (b.is_null()) continue;
    if (!any_budget) {
      h += "<h2>Error budget (first frame)</h2>\n<p>Each row replaces one approximation by its exact counterpart; <em>share</em> is the "
           "fraction of the method's &alpha; RMSE that goes away. Shares need not add up to 1: stages interact.</p>\n";
      any_budget = true;
    }
    // The budget may run at a fraction of the output (--budget-scale).
    const std::string at = b.contains("size") && b["size"] != r["size"]
                               ? " at " + std::to_string(b["size"][0].get<int>()) + "&times;" + std::to_string(b["size"][1].get<int>())
                               : std::string();
    h += "<h3>" + esc(it.key()) + ": &alpha; RMSE " + num(b["alpha_rmse"]) + ", radiance RMSE " + num(b["radiance_rmse"]) + at +
         "</h3>\n<table><tr><th class=l>stage made exact</th><th>&alpha; RMSE</th><th>radiance RMSE</th><th>share</th><th class=l></th><th "
         "class=l>note</th></tr>\n";
    for (const auto& s : b["stages"]) {
      const double share = s.value("share", 0.0);
      h += "<tr><td class=l>" + esc(s.value("stage", "")) + "</td><td>" + num(s["alpha_rmse"]) + "</td><td>" + num(s["radiance_rmse"]) +
           "</td><td>" + num(s["share"]) +
           "</td><td class=l><span class=bar style=\"width:" + std::to_string(int(std::round(std::max(0.0, std::min(1.0, share)) * 200))) +
           "px\"></span></td><td class=l>" + esc(s.value("note", "")) + "</td></tr>\n";
    }
    h += "</table>\n";
  }
  const auto& rf = json_get(r, "reference.frames");
  if (rf.is_array() && !rf.empty() && rf[0].contains("density_model")) {
    h += "<h2>Method-independent stages</h2>\n<table><tr><th class=l>stage</th><th>RMSE</th><th>max</th></tr>\n<tr><td class=l>density "
         "model "
         "(article &tau;(1&minus;d/r) vs true linear falloff), &alpha;</td><td>" +
         num(rf[0]["density_model"]["alpha"]["rmse"]) + "</td><td>" + num(rf[0]["density_model"]["alpha"]["max"]) +
         "</td></tr>\n<tr><td class=l>compositing (sorted blend vs exact integration), radiance</td><td>" +
         num(rf[0]["compositing"]["radiance"]["rmse"]) + "</td><td>" + num(rf[0]["compositing"]["radiance"]["max"]) +
         "</td></tr>\n</table>\n";
  }
  return h;
}

}  // namespace

// Its part of results.schema.json (report/schemas/): the schema of a
// frame's "budget" and of a method's (nullptr: none there).
constexpr const char* kFrameSchema = R"json({"type": "object", "required": ["size", "alpha_rmse", "radiance_rmse", "stages", "reference_stages", "shapley"], "additionalProperties": false, "properties": {"size": {"type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 2, "maxItems": 2}, "alpha_rmse": {"type": "number"}, "radiance_rmse": {"type": "number"}, "stages": {"type": "array", "items": {"type": "object", "required": ["stage", "alpha_rmse", "radiance_rmse", "share"], "additionalProperties": false, "properties": {"stage": {"type": "string"}, "alpha_rmse": {"type": "number"}, "radiance_rmse": {"type": "number"}, "share": {"type": "number"}, "note": {"type": "string"}}}}, "reference_stages": {"$ref": "#/definitions/reference_frame"}, "shapley": {"type": "object", "required": ["measure", "total", "stages", "residual", "residual_fraction", "renders", "top"], "additionalProperties": false, "properties": {"measure": {"const": "alpha_mse"}, "total": {"type": "number", "minimum": 0}, "residual": {"type": "number", "minimum": 0}, "residual_fraction": {"type": "number"}, "renders": {"$ref": "#/definitions/count", "description": "the subsets of stages measured, 2^k - 1 (a subset holding a moot stage reuses the render of the subset without it)"}, "top": {"type": ["string", "null"]}, "stages": {"type": "array", "items": {"type": "object", "required": ["stage", "alpha_mse", "fraction"], "additionalProperties": false, "properties": {"stage": {"type": "string"}, "alpha_mse": {"type": "number"}, "fraction": {"type": "number"}}}}}}}})json";
constexpr const char* kMethodSchema = nullptr;

const MetricGroup& budget_group() {
  static const MetricGroup row = {"budget",
                                  "the error budget: each approximation made exact in turn",
                                  1,
                                  0,
                                  false,
                                  budget_prepare,
                                  budget_frame,
                                  nullptr,
                                  nullptr,
                                  {},
                                  {},
                                  {"budget.alpha_rmse", "budget.radiance_rmse"},
                                  false,
                                  budget_report, kFrameSchema, kMethodSchema};
  return row;
}

}  // namespace sbv
