// Atomic output: write to a temporary file in the destination folder, then
// rename over the destination, so a reader never sees a half-written file
// and a failure leaves the previous file untouched.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace sbv {

// Writes `data` to `path` atomically. Throws sbv::Error on failure.
void write_file_atomic(const std::string& path, const std::string& data);

// Calls `write(tmp_path)` to produce the file under a temporary name next to
// `path`, then renames it to `path`. The temporary is removed if `write`
// throws. The extension of `path` is kept on the temporary name so that
// format-guessing writers (OpenImageIO) pick the right format.
void write_atomic_with(const std::string& path, const std::function<void(const std::string&)>& write);

// A run's output folder, written as a whole. Files go into a fresh staging
// folder beside `dir` (".NAME.staging-PID"); commit() moves it into place,
// replacing the previous folder. A run that fails or is killed before
// commit() leaves the previous results untouched, and the next run removes
// staging folders and temporaries left by processes that no longer exist.
// The constructor checks that the output can be written before any work
// starts. Errors are sbv::Error of kind output; a folder that is or holds
// one of `inputs` (what the run reads, which replacing the folder would
// delete) is refused first, as an input error at --out.
class OutputRun {
 public:
  explicit OutputRun(const std::string& dir, const std::vector<std::string>& inputs = {});
  ~OutputRun();
  OutputRun(const OutputRun&) = delete;
  OutputRun& operator=(const OutputRun&) = delete;

  const std::string& path() const { return staging_; }  // write here
  void commit();

 private:
  std::string dir_, staging_;
  bool committed_ = false;
};

// Creates a folder and its parents; throws sbv::Error on failure.
void make_dirs(const std::string& dir);

// Reads a whole file; throws sbv::Error if it cannot be read.
std::string read_file(const std::string& path);

}  // namespace sbv
