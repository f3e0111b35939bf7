// The HTML report of a validation run, made from its results.json and
// gates alone (nothing is recomputed). Images are referenced by the paths
// `sbv validate` writes next to it.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace sbv {

std::string html_report(const nlohmann::json& results);

}  // namespace sbv
