// Atomic output: write to a temporary file in the destination folder, then
// rename over the destination, so a reader never sees a half-written file
// and a failure leaves the previous file untouched.
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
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
// delete), and an existing non-empty folder without output_marker() (not
// sbv's), are refused first, as input errors at --out.
class OutputRun {
 public:
  // `run` names the run in the folder's marker (the command line, the build).
  explicit OutputRun(const std::string& dir, const std::vector<std::string>& inputs = {}, const std::string& run = "");
  ~OutputRun();
  OutputRun(const OutputRun&) = delete;
  OutputRun& operator=(const OutputRun&) = delete;

  const std::string& path() const { return staging_; }  // write here
  void commit();

 private:
  std::string dir_, staging_;
  bool committed_ = false;
};

// The file every output folder holds ("made by sbv"): OutputRun replaces
// an existing non-empty folder only where it is there.
const char* output_marker();

// Refuses, before any work, an output file (option, path) that is one of
// the run's inputs, lies inside `out_dir` (replaced whole at the end) or
// is a folder. Throws sbv::Error of kind input at the option.
void check_output_paths(const std::string& out_dir, const std::vector<std::string>& inputs,
                        const std::vector<std::pair<std::string, std::string>>& outputs);

// Creates a folder and its parents; throws sbv::Error on failure.
void make_dirs(const std::string& dir);

// Reads a whole file; throws sbv::Error if it cannot be read.
std::string read_file(const std::string& path);

// Opens a regular file for reading without ever blocking (a FIFO or a
// device is refused, never waited on) and of at most `max_bytes`; its fd
// and *size, or -1 with *why saying what the path is or why it cannot be
// opened. The one way sbv opens an input (scenes and the files they name
// included).
int open_regular(const std::string& path, uint64_t max_bytes, uint64_t* size, std::string* why);

// Reads `size` bytes of `fd` into *out; false with *why if it cannot.
bool read_all(int fd, uint64_t size, std::vector<unsigned char>* out, std::string* why);

// An input file's size, after open_regular's checks. Throws sbv::Error of
// kind input naming the path.
uint64_t check_input_file(const std::string& path, uint64_t max_bytes);

// Reads a whole input file with open_regular's checks, from the same open
// descriptor (a file swapped for a FIFO after the check still cannot
// block the read).
std::string read_input_file(const std::string& path, uint64_t max_bytes);

}  // namespace sbv
