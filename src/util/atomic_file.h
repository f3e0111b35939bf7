// Atomic output: write to a temporary file in the destination folder, then
// rename over the destination, so a reader never sees a half-written file
// and a failure leaves the previous file untouched.
#pragma once

#include <functional>
#include <string>

namespace sbv {

// Writes `data` to `path` atomically. Throws sbv::Error on failure.
void write_file_atomic(const std::string& path, const std::string& data);

// Calls `write(tmp_path)` to produce the file under a temporary name next to
// `path`, then renames it to `path`. The temporary is removed if `write`
// throws. The extension of `path` is kept on the temporary name so that
// format-guessing writers (OpenImageIO) pick the right format.
void write_atomic_with(const std::string& path, const std::function<void(const std::string&)>& write);

// Creates a folder and its parents; throws sbv::Error on failure.
void make_dirs(const std::string& dir);

// Reads a whole file; throws sbv::Error if it cannot be read.
std::string read_file(const std::string& path);

}  // namespace sbv
