// A summary of a loaded scene, for `sbv info` (JSON and text).
#pragma once

#include <sbv/util/api.h>

#include <sbv/scene/scene.h>

#include <nlohmann/json.hpp>
#include <string>

namespace sbv {
SBV_API_BEGIN

// Counts and parameters of the scene (docs/commands.md, "sbv info").
nlohmann::json scene_info(const Scene& scene);

// The same as a short human-readable text.
std::string scene_info_text(const nlohmann::json& info);

SBV_API_END
}  // namespace sbv
