// The pages of `sbv pareto` and `sbv scaling`, made from their JSON alone:
// for pareto a plot per error measure (run time against error, log scales,
// the Pareto front drawn) as standalone SVG, and pareto.html with the plots
// inline, the article's Fig. 5.1.8 table and every point in a table; for
// scaling a log-log plot of cost per axis with the fitted exponents, and
// scaling.html.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace sbv {

// The plot of one measure (a name in pareto["measures"]) as an SVG document.
std::string pareto_svg(const nlohmann::json& pareto, const std::string& measure);

std::string pareto_html(const nlohmann::json& pareto);

// The cost curves of one axis (a name in scaling["axes"]) as an SVG document.
std::string scaling_svg(const nlohmann::json& scaling, const std::string& axis);

std::string scaling_html(const nlohmann::json& scaling);

}  // namespace sbv
