// Prints report/schemas/results.schema.json as the metric groups' rows
// make it (results_schema, app/validation.h): ctest
// schemas.results_follow_rows compares it with the file. With --without
// GROUP, the table less that row (the test's control: a row the file does
// not follow).
#include <sbv/app/validation.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2 && !(argc == 4 && std::string(argv[2]) == "--without")) {
    std::fprintf(stderr, "usage: sbv_schema_rows results.schema.json [--without GROUP]\n");
    return 2;
  }
  std::vector<sbv::MetricGroup> groups;
  for (const sbv::MetricGroup& g : sbv::metric_groups())
    if (argc == 2 || g.name != std::string(argv[3])) groups.push_back(g);
  std::ifstream in(argv[1], std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  const nlohmann::ordered_json schema = sbv::results_schema(nlohmann::ordered_json::parse(text), groups);
  std::printf("%s\n", schema.dump(1).c_str());
  return 0;
}
