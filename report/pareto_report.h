// The pages of `sbv pareto`, made from pareto.json alone: a plot per error
// measure (run time against error, log scales, the Pareto front drawn) as
// standalone SVG, and pareto.html with the plots inline, the article's
// Fig. 5.1.8 table and every point in a table.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace sbv {

// The plot of one measure (a name in pareto["measures"]) as an SVG document.
std::string pareto_svg(const nlohmann::json& pareto, const std::string& measure);

std::string pareto_html(const nlohmann::json& pareto);

}  // namespace sbv
