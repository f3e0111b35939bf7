// Digests of a folder of sbv outputs, one line per file, sorted by path:
// results.json with what differs between identical runs removed (timings,
// the command line, the build id, hashes of files this build wrote), every EXR by its size, channel names,
// pixels and provenance attributes (not sbv:build), every PNG by its bytes.
// tests/outputs/outputs.cmake compares them with digests.txt.
#include <sbv/io/image_io.h>
#include <sbv/util/hash.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// What two runs of one command on one build may differ in.
bool volatile_key(const std::string& k) {
  return k == "command_line" || k == "build" || k == "run" || (k.size() >= 7 && k.compare(k.size() - 7, 7, "seconds") == 0);
}

// The candidate `check` reads here is an EXR this build wrote, whose bytes
// hold the build id: its file hash follows the build, not the outputs.
void strip_candidate_hashes(nlohmann::json& results) {
  if (!results.is_object() || !results.contains("provenance")) return;
  nlohmann::json& p = results["provenance"];
  if (p.is_object() && p.contains("candidates"))
    for (auto& c : p["candidates"])
      if (c.is_object()) c.erase("hash");
}

void strip(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();)
      if (volatile_key(it.key())) it = j.erase(it);
      else strip(*it++);
  } else if (j.is_array()) {
    for (auto& v : j) strip(v);
  }
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string digest(const fs::path& p) {
  sbv::Fnv1a h;
  const std::string ext = p.extension().string();
  if (ext == ".json") {
    nlohmann::json j = nlohmann::json::parse(file_bytes(p));
    strip(j);
    strip_candidate_hashes(j);
    h.add(j.dump());
  } else if (ext == ".exr") {
    const sbv::ChannelImage img = sbv::read_image(p.string());
    h.add(&img.width, sizeof img.width);
    h.add(&img.height, sizeof img.height);
    for (const std::string& n : img.names) h.add(n + "\n");
    h.add(img.data.data(), img.data.size() * sizeof(float));
    for (const char* a : {"worldToCamera", "worldToNDC", "sbv:scene", "sbv:scene_hash", "sbv:camera", "sbv:time", "sbv:version",
                          "sbv:options", "sbv:cache_key"})
      h.add(std::string(a) + "=" + sbv::image_attribute(p.string(), a) + "\n");
  } else {
    h.add(file_bytes(p));
  }
  return h.hex();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: sbv_output_digest DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  std::vector<std::string> lines;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext != ".json" && ext != ".exr" && ext != ".png") continue;
    lines.push_back(fs::relative(e.path(), root).generic_string() + " " + digest(e.path()));
  }
  std::sort(lines.begin(), lines.end());
  for (const std::string& l : lines) std::printf("%s\n", l.c_str());
  return 0;
}
