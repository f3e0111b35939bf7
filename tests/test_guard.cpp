// Nothing lost, nothing stale: the one JSON reader, inputs that must be
// regular files, output folders sbv replaces only where it made them,
// output files checked against the inputs, and reference-cache entries
// served only when their own header matches their key.
#include <sbv/app/validation.h>
#include "test_util.h"
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/util/json_read.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <sys/stat.h>

namespace sbv {
namespace {

// The error `f` throws (its what()), or "no error".
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

bool has(const std::string& text, const std::string& words) { return text.find(words) != std::string::npos; }

TEST(JsonReader, LocatesWhatTheLibraryWouldTakeOrMisplace) {
  // Duplicate keys: the library keeps the last; the reader refuses, at the key.
  EXPECT_EQ(error_of([] { parse_json(R"({"a": {"b": 1, "c": [0, {"b": 2, "b": 3}]}})", "f.json"); }),
            "f.json: /a/c/1/b: the key \"b\" is given twice in one object (which one counts is undefined)");
  EXPECT_EQ(error_of([] { parse_json(R"({"thresholds": [1], "thresholds": []})", "t.json"); }),
            "t.json: /thresholds: the key \"thresholds\" is given twice in one object (which one counts is undefined)");
  // A number beyond a double: line and column (the library gives no pointer for it).
  EXPECT_TRUE(has(error_of([] { parse_json("{\n  \"bound\": 1e999\n}", "b.json"); }), "b.json: line 2, column 12: a number outside the range"))
      << error_of([] { parse_json("{\n  \"bound\": 1e999\n}", "b.json"); });
  // Syntax errors by line and column, in the reader's words only.
  const std::string syntax = error_of([] { parse_json("{\n  \"a\": 1,\n  }\n", "s.json"); });
  EXPECT_TRUE(has(syntax, "s.json: line 3, column 3: ")) << syntax;
  EXPECT_FALSE(has(syntax, "json.exception")) << syntax;
  // Nesting: the limit holds, and one level less parses (the control).
  JsonLimits lim;
  lim.max_depth = 8;
  EXPECT_TRUE(has(error_of([&] { parse_json("[[[[[[[[[1]]]]]]]]]", "d.json", lim); }), "d.json: /0/0/0/0/0/0/0/0: nests deeper than sbv's limit of 8"))
      << error_of([&] { parse_json("[[[[[[[[[1]]]]]]]]]", "d.json", lim); });
  EXPECT_EQ(error_of([&] { parse_json("[[[[[[[[1]]]]]]]]", "d.json", lim); }), "no error");
  // 100k deep (what crashed sbv): refused, not a stack overflow.
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_TRUE(has(error_of([&] { parse_json(deep, "deep.json"); }), "nests deeper than sbv's limit of 128"));
  // The control: a sound document is exactly what the library reads.
  const std::string ok = R"({"x": [1, 2.5, -3e-300, 1e308, "a/b~c", null, true], "y": {"z": {}}})";
  EXPECT_EQ(parse_json(ok, "ok.json"), nlohmann::json::parse(ok));
  // Typed access, located.
  const nlohmann::json j = parse_json(ok, "ok.json");
  EXPECT_EQ(error_of([&] { json_number(json_pointer_at(j, "ok.json", "/x/4"), "ok.json", "/x/4"); }),
            "ok.json: /x/4: expected a number, got a string");
  EXPECT_EQ(error_of([&] { json_pointer_at(j, "ok.json", "/y/w"); }), "ok.json: /y/w: missing");
  EXPECT_EQ(json_number(json_pointer_at(j, "ok.json", "/x/1"), "ok.json", "/x/1"), 2.5);
}

TEST(InputFiles, OnlyRegularFilesAreRead) {
  const std::string dir = test::temp_dir("inputs");
  const std::string fifo = dir + "/fifo.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // A FIFO with no writer would block a plain read forever.
  EXPECT_EQ(error_of([&] { read_input_file(fifo, 1 << 20); }), fifo + ": is not a regular file: a FIFO (named pipe)");
  EXPECT_EQ(error_of([&] { read_json_file(fifo); }), fifo + ": is not a regular file: a FIFO (named pipe)");
  EXPECT_EQ(error_of([] { read_input_file("/dev/zero", 1 << 20); }), "/dev/zero: is not a regular file: a character device");
  EXPECT_EQ(error_of([&] { read_input_file(dir, 1 << 20); }), dir + ": is a folder, not a file");
  const std::string big = test::write_temp("big.json", std::string(100, ' ') + "{}");
  EXPECT_TRUE(has(error_of([&] { read_input_file(big, 64); }), "holds 102 bytes, more than sbv's limit of 64 bytes for it"));
  // The control: a regular file within the limit reads whole.
  EXPECT_EQ(read_input_file(big, 102).size(), 102u);
  EXPECT_EQ(read_json_file(big), nlohmann::json::object());
}

TEST(Output, AFolderSbvDidNotMakeIsNeverReplaced) {
  const std::string root = test::temp_dir("not_sbvs");
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  const std::string theirs = root + "/theirs";
  make_dirs(theirs + "/deep");
  write_file_atomic(theirs + "/deep/thesis.txt", "precious");
  EXPECT_EQ(test::run_sbv("reference " + scene + " --size 16x16 --out " + theirs), 4);
  EXPECT_EQ(read_file(theirs + "/deep/thesis.txt"), "precious");
  EXPECT_FALSE(std::filesystem::exists(theirs + "/reference.exr"));
  // An empty folder is taken, and so, again and again, is a folder sbv made
  // (the controls), even after a file was added to it.
  make_dirs(root + "/empty");
  EXPECT_EQ(test::run_sbv("reference " + scene + " --size 16x16 --out " + root + "/empty"), 0);
  EXPECT_TRUE(std::filesystem::exists(root + "/empty/" + output_marker()));
  write_file_atomic(root + "/empty/note.txt", "mine");
  EXPECT_EQ(test::run_sbv("reference " + scene + " --size 16x16 --out " + root + "/empty"), 0);
  EXPECT_FALSE(std::filesystem::exists(root + "/empty/note.txt"));
  // The marker is what makes a folder sbv's: without it, refused.
  std::filesystem::remove(root + "/empty/" + output_marker());
  EXPECT_EQ(test::run_sbv("reference " + scene + " --size 16x16 --out " + root + "/empty"), 4);
  EXPECT_TRUE(std::filesystem::exists(root + "/empty/reference.exr"));
}

TEST(Output, OutputFilesAreCheckedAgainstInputsAndTheFolder) {
  const std::string root = test::temp_dir("out_files");
  const std::string scene = root + "/scene.gltf";
  write_file_atomic(scene, read_file(test::source_path("scenes/single-sphere/single-sphere.gltf")));
  const std::string before = read_file(scene);
  const std::string run = "validate " + scene + " --size 16x16 --methods planar --metrics pixel ";
  EXPECT_EQ(test::run_sbv(run + "--junit " + scene + " --out " + root + "/v"), 4);
  EXPECT_EQ(test::run_sbv(run + "--junit " + root + "/./scene.gltf --out " + root + "/v"), 4);
  EXPECT_EQ(read_file(scene), before);
  EXPECT_EQ(test::run_sbv(run + "--junit " + root + "/v/junit.xml --out " + root + "/v"), 4);  // would vanish with the folder
  EXPECT_EQ(test::run_sbv("camera " + scene + " --particles " + scene), 4);
  EXPECT_EQ(read_file(scene), before);
  EXPECT_EQ(error_of([&] { check_output_paths(root + "/v", {scene}, {{"--junit", root}}); }),
            "--junit: \"" + root + "\" is \"" + scene + "\", which this run reads; writing it would destroy the input: name another file");
  // The control: beside the folder, the file is written.
  EXPECT_EQ(test::run_sbv(run + "--junit " + root + "/junit.xml --out " + root + "/v"), 0);
  EXPECT_TRUE(has(read_file(root + "/junit.xml"), "<testsuite"));
}

// A cache entry whose EXR is another scene's, under the right key, is
// rejected by the EXR's own header, rendered again, and the answer is the
// uncached run's; the untouched entry is a hit (the control).
TEST(ReferenceCache, ASwappedImageIsRejectedAndRenderedAgain) {
  const std::string root = test::temp_dir("swap");
  const std::string duck = test::source_path("scenes/duck-smoke/duck-smoke.gltf");
  const std::string sphere = test::source_path("scenes/single-sphere/single-sphere.gltf");
  const std::string opts = " --size 16x16 --methods planar --metrics pixel --quiet";
  ASSERT_EQ(test::run_sbv("validate " + duck + opts + " --reference-cache " + root + "/a --out " + root + "/o1"), 0);
  ASSERT_EQ(test::run_sbv("validate " + sphere + opts + " --reference-cache " + root + "/b --out " + root + "/o2"), 0);
  auto only = [](const std::string& dir, const std::string& ext) {
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ext) return e.path().string();
    return std::string();
  };
  const std::string a_exr = only(root + "/a", ".exr"), b_exr = only(root + "/b", ".exr");
  ASSERT_FALSE(a_exr.empty());
  ASSERT_FALSE(b_exr.empty());
  const nlohmann::json first = read_json_file(root + "/o1/results.json");
  // The control: the untouched entry is served.
  ASSERT_EQ(test::run_sbv("validate " + duck + opts + " --reference-cache " + root + "/a --out " + root + "/o3"), 0);
  const nlohmann::json hit = read_json_file(root + "/o3/results.json");
  EXPECT_EQ(hit["reference"]["cache"]["hits"], 1);
  std::filesystem::copy_file(b_exr, a_exr, std::filesystem::copy_options::overwrite_existing);
  ASSERT_EQ(test::run_sbv("validate " + duck + opts + " --reference-cache " + root + "/a --out " + root + "/o4"), 0);
  const nlohmann::json again = read_json_file(root + "/o4/results.json");
  EXPECT_EQ(again["reference"]["cache"]["hits"], 0);
  EXPECT_EQ(again["reference"]["cache"]["misses"], 1);
  ASSERT_EQ(again["reference"]["cache"]["rejected"].size(), 1u);
  EXPECT_TRUE(has(again["reference"]["cache"]["rejected"][0].get<std::string>(), "another key"));
  EXPECT_EQ(again["results"]["planar"]["frames"][0]["pixel"]["alpha"]["rmse"], first["results"]["planar"]["frames"][0]["pixel"]["alpha"]["rmse"]);
  // The entry was replaced: the next run hits again.
  ASSERT_EQ(test::run_sbv("validate " + duck + opts + " --reference-cache " + root + "/a --out " + root + "/o5"), 0);
  EXPECT_EQ(read_json_file(root + "/o5/results.json")["reference"]["cache"]["hits"], 1);
}

// A cache entry that is a FIFO or a folder is refused at once with its
// path (a FIFO would block the read forever); the control is the hit above.
TEST(ReferenceCache, AnEntryThatIsNotAFileIsRefusedAtOnce) {
  const std::string root = test::temp_dir("cache_fifo");
  const std::string scene = test::source_path("scenes/single-sphere/single-sphere.gltf");
  const std::string run = "validate " + scene + " --size 16x16 --methods planar --metrics pixel --quiet --reference-cache " + root + "/c --out ";
  ASSERT_EQ(test::run_sbv(run + root + "/o1"), 0);
  std::string key;
  for (const auto& e : std::filesystem::directory_iterator(root + "/c"))
    if (e.path().extension() == ".key") key = e.path().string();
  ASSERT_FALSE(key.empty());
  std::filesystem::remove(key);
  ASSERT_EQ(::mkfifo(key.c_str(), 0600), 0);
  EXPECT_EQ(test::run_sbv(run + root + "/o2"), 4);
  std::filesystem::remove(key);
  make_dirs(key);
  EXPECT_EQ(test::run_sbv(run + root + "/o3"), 4);
  std::filesystem::remove(key);
  EXPECT_EQ(test::run_sbv(run + root + "/o4"), 0);  // a plain miss again: rendered and added
}

// results.json says what it came from: the build, the scene's bytes and
// every file it names, the options; an edited file changes its hash.
TEST(Provenance, ResultsNameTheirInputsByContent) {
  const std::string root = test::temp_dir("prov");
  for (const char* f : {"duck-smoke.gltf", "Duck0.bin", "DuckCM.png"})
    std::filesystem::copy_file(test::source_path(std::string("scenes/duck-smoke/") + f), root + "/" + f);
  const nlohmann::json p1 = scene_provenance(root + "/duck-smoke.gltf");
  ASSERT_EQ(p1["files"].size(), 2u);
  EXPECT_EQ(p1["files"][0]["uri"], "Duck0.bin");
  EXPECT_EQ(p1["files"][0]["pointer"], "/buffers/0/uri");
  std::string bin = read_file(root + "/Duck0.bin");
  bin[100] = char(bin[100] ^ 1);
  write_file_atomic(root + "/Duck0.bin", bin);
  const nlohmann::json p2 = scene_provenance(root + "/duck-smoke.gltf");
  EXPECT_NE(p2["hash"], p1["hash"]);
  EXPECT_NE(p2["files"][0]["hash"], p1["files"][0]["hash"]);
  EXPECT_EQ(p2["files"][1]["hash"], p1["files"][1]["hash"]);  // the control: the image is unchanged
}

// On every model under scenes/ (real models with external buffers and
// textures, GLBs, data: URIs): provenance lists exactly the buffer and
// image files the JSON names, each hashed as its own bytes hash (computed
// here with the plain reader), and the scene's hash is its content hash.
TEST(Provenance, EveryModelListsEveryFileItNames) {
  size_t models = 0, files = 0;
  for (const std::string& path : test::every_model()) {
    SCOPED_TRACE(path);
    const nlohmann::json p = scene_provenance(path);
    EXPECT_EQ(p["hash"], scene_content_hash(path));
    size_t expected = 0;
    if (std::filesystem::path(path).extension() == ".gltf") {
      const nlohmann::json doc = nlohmann::json::parse(read_file(path));
      for (const char* list : {"buffers", "images"})
        if (doc.contains(list))
          for (const auto& item : doc[list])
            if (item.contains("uri") && item["uri"].get<std::string>().rfind("data:", 0) != 0) ++expected;
    }
    ASSERT_EQ(p["files"].size(), expected);
    for (const auto& f : p["files"]) {
      const std::string bytes = read_file((std::filesystem::path(path).parent_path() / f["uri"].get<std::string>()).string());
      EXPECT_EQ(f["bytes"], bytes.size()) << f["uri"];
      EXPECT_EQ(f["hash"], fnv1a_hex(bytes)) << f["uri"];
    }
    ++models;
    files += expected;
  }
  EXPECT_GT(models, 8u);
  EXPECT_GT(files, 8u);  // the real models name their buffers and textures
}

}  // namespace
}  // namespace sbv
