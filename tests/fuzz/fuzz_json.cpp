// libFuzzer entry point for sbv's JSON inputs other than scenes: the bytes
// as a thresholds file (load_thresholds, both gate catalogues) and as a
// shard's results.json (read_shard, then merge_shards of it alone and of it
// twice). Every input must end in a result or an sbv::Error naming the
// file; anything else (a crash, a sanitizer report, another exception, a
// hang) is a finding.
//   build:  cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DSBV_FUZZ=ON
//           cmake --build build-fuzz --target sbv_fuzz_json
//   run:    build-fuzz/tests/fuzz/sbv_fuzz_json CORPUS tests/fuzz/json-corpus
#include <sbv/app/gates.h>
#include <sbv/app/merge.h>
#include <sbv/app/validation.h>
#include <sbv/util/error.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <unistd.h>

namespace {

// One file per process, rewritten for each input.
const std::string& input_path() {
  static const std::string path = "/tmp/sbv_fuzz_json_" + std::to_string(::getpid()) + ".json";
  return path;
}

template <class F>
void expect_result_or_located_error(const F& f) {
  try {
    f();
  } catch (const sbv::Error& e) {
    if (e.where().file != input_path()) {
      std::fprintf(stderr, "error without the file's name: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not an sbv::Error: %s\n", e.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(input_path().c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  expect_result_or_located_error([] { (void)sbv::load_thresholds(input_path(), sbv::validate_gate_catalog()); });
  expect_result_or_located_error([] { (void)sbv::load_thresholds(input_path(), sbv::check_gate_catalog()); });
  expect_result_or_located_error([] {
    const sbv::ShardFile s = sbv::read_shard(input_path());
    (void)sbv::merge_shards({s});
    (void)sbv::merge_shards({s, s});
  });
  return 0;
}
