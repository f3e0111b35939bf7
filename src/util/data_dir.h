// Where sbv's bundled data is: the scenes (each with its thresholds.json)
// and the JSON schemas, installed under share/sbv.
#pragma once

#include <sbv/util/api.h>

#include <string>

namespace sbv {
SBV_API_BEGIN

// The folder holding scenes/ and schemas/, the first that exists of:
// $SBV_DATA_DIR; share/sbv beside the installed library or executable
// that holds this code (LIBDIR/../share/sbv, BINDIR/../share/sbv); the
// source tree it was built from. Throws sbv::Error naming them when none
// does.
std::string data_dir();

// A bundled scene by name ("duck-smoke"): DATA/scenes/NAME/NAME.gltf, and
// its thresholds. Throws sbv::Error listing the bundled scenes otherwise.
std::string bundled_scene(const std::string& name);
std::string bundled_thresholds(const std::string& name);

// A schema by name ("results", "thresholds"): DATA/schemas/NAME.schema.json.
std::string schema_file(const std::string& name);

SBV_API_END
}  // namespace sbv
