// The HTML report of a validation run, made from its results.json and
// gates alone (nothing is recomputed). Images are referenced by the paths
// `sbv validate` writes next to it, or by what `src` makes of them (a data:
// URI for a self-contained page, --embed).
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace sbv {

// An image's address in the page from its path relative to results.json.
using ImageSource = std::function<std::string(const std::string& relative_path)>;

// A metric group's section of the page, made from the results alone
// (empty where the results have none of the group's figures).
using ReportSection = std::string (*)(const nlohmann::json& results);

// The page: header, gates, summary, plots, pictures, then `sections` (the
// metric groups' rows' report sections, metric_groups() in app/validation.h).
std::string html_report(const nlohmann::json& results, const ImageSource& src = {}, const std::vector<ReportSection>& sections = {});

}  // namespace sbv
