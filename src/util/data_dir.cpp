#include <sbv/util/data_dir.h>

#include <sbv/util/code_dir.h>
#include <sbv/util/error.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <vector>

namespace fs = std::filesystem;

namespace sbv {

namespace {

// The folders data_dir() tries, in order.
std::vector<fs::path> candidates() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("SBV_DATA_DIR"); env && *env) out.emplace_back(env);
  // Beside the shared object or executable that holds sbv's code.
  const fs::path code = code_dir();
  out.push_back(code / SBV_DATA_FROM_LIB);
  out.push_back(code / SBV_DATA_FROM_BIN);
  out.emplace_back(SBV_SOURCE_DATA_DIR);
  return out;
}

// schemas/ in an installed tree, report/schemas/ in the source tree.
fs::path schemas_dir(const fs::path& data) {
  std::error_code ec;
  return fs::is_directory(data / "schemas", ec) ? data / "schemas" : data / "report" / "schemas";
}

bool holds_data(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "scenes", ec) && fs::is_directory(schemas_dir(dir), ec);
}

}  // namespace

std::string data_dir() {
  std::string tried;
  for (const fs::path& d : candidates()) {
    if (holds_data(d)) return fs::weakly_canonical(d).string();
    tried += (tried.empty() ? "" : ", ") + d.string();
  }
  throw Error({"", "data"}, "sbv's bundled scenes and schemas are not installed: tried " + tried + " (set SBV_DATA_DIR)");
}

std::string bundled_scene(const std::string& name) {
  const fs::path data = data_dir();
  const fs::path file = data / "scenes" / name / (name + ".gltf");
  std::error_code ec;
  if (name.find('/') == std::string::npos && fs::is_regular_file(file, ec)) return file.string();
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(data / "scenes", ec))
    if (fs::is_regular_file(e.path() / (e.path().filename().string() + ".gltf"), ec)) names.insert(e.path().filename().string());
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  throw Error({(data / "scenes").string(), "scene"}, "no bundled scene \"" + name + "\"; there are " + list);
}

std::string bundled_thresholds(const std::string& name) {
  const fs::path file = fs::path(bundled_scene(name)).parent_path() / "thresholds.json";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw Error({file.string(), ""}, "the bundled scene \"" + name + "\" has no thresholds.json");
  return file.string();
}

std::string schema_file(const std::string& name) {
  const fs::path file = schemas_dir(data_dir()) / (name + ".schema.json");
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw Error({file.string(), ""}, "no schema \"" + name + "\"");
  return file.string();
}

}  // namespace sbv
