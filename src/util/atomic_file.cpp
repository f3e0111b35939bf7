#include "util/atomic_file.h"

#include "util/error.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <signal.h>
#include <unistd.h>

namespace sbv {
namespace fs = std::filesystem;

namespace {
std::string temp_name_for(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  fs::path p(path);
  std::string stem = p.stem().string();
  std::string ext = p.extension().string();
  std::string name = "." + stem + ".tmp" + std::to_string(::getpid()) + "_" +
                     std::to_string(counter++) + ext;
  return (p.parent_path() / name).string();
}
}  // namespace

void write_atomic_with(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = temp_name_for(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error({path, ""}, "cannot move the finished file into place: " + ec.message(), ErrorKind::output);
  }
}

void write_file_atomic(const std::string& path, const std::string& data) {
  write_atomic_with(path, [&](const std::string& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw Error({path, ""}, std::string("cannot open for writing: ") + std::strerror(errno), ErrorKind::output);
    const size_t n = std::fwrite(data.data(), 1, data.size(), f);
    const bool ok = n == data.size() && std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
    const int err = errno;
    std::fclose(f);
    if (!ok) throw Error({path, ""}, std::string("write failed: ") + std::strerror(err), ErrorKind::output);
  });
}

void make_dirs(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error({dir, ""}, "cannot create the output folder: " + ec.message(), ErrorKind::output);
}

namespace {
// The pid in a name "<prefix><pid>..." if that process no longer exists.
bool left_by_dead_process(const std::string& name, const std::string& prefix) {
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
  return pid > 0 && pid != long(::getpid()) && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH;
}
}  // namespace

OutputRun::OutputRun(const std::string& dir, const std::vector<std::string>& inputs) : dir_(dir) {
  fs::path d(dir);
  if (d.filename().empty()) d = d.parent_path();  // "out/" -> "out"
  dir_ = d.string();
  std::error_code ec;
  const fs::path out_abs = fs::weakly_canonical(fs::absolute(d, ec), ec);
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    const fs::path p = fs::weakly_canonical(fs::absolute(in, ec), ec);
    const auto mismatch = std::mismatch(out_abs.begin(), out_abs.end(), p.begin(), p.end());
    if (mismatch.first == out_abs.end())  // the folder itself or inside it
      throw Error({"", "--out"}, "the folder \"" + printable(dir_) + "\" holds \"" + printable(in) +
                                      "\", which this run reads and its results would replace; write them to another folder");
  }
  const fs::path parent = d.parent_path().empty() ? fs::path(".") : d.parent_path();
  const std::string name = d.filename().string();
  if (fs::exists(d, ec) && !fs::is_directory(d, ec))
    throw Error({dir_, ""}, "the output path exists and is not a folder", ErrorKind::output);
  fs::create_directories(parent, ec);
  if (ec) throw Error({parent.string(), ""}, "cannot create the output's parent folder: " + ec.message(), ErrorKind::output);
  // What killed runs left: staging folders and old copies beside the
  // output, temporaries inside it.
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string n = e.path().filename().string();
    if (left_by_dead_process(n, "." + name + ".staging-") || left_by_dead_process(n, "." + name + ".old-"))
      fs::remove_all(e.path(), ec);
  }
  if (fs::is_directory(d, ec))
    for (const auto& e : fs::recursive_directory_iterator(d, ec)) {
      const std::string n = e.path().filename().string();
      const size_t at = n.find(".tmp");
      if (!n.empty() && n[0] == '.' && at != std::string::npos && left_by_dead_process(n.substr(at), ".tmp"))
        fs::remove(e.path(), ec);
    }
  staging_ = (parent / ("." + name + ".staging-" + std::to_string(::getpid()))).string();
  fs::remove_all(staging_, ec);
  fs::create_directory(staging_, ec);
  if (ec) throw Error({dir_, ""}, "cannot write the output folder: " + ec.message(), ErrorKind::output);
  // A probe file: a read-only or full file system fails here, before any work.
  write_file_atomic(staging_ + "/.probe", "sbv\n");
  fs::remove(staging_ + "/.probe", ec);
}

OutputRun::~OutputRun() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void OutputRun::commit() {
  std::error_code ec;
  const fs::path d(dir_);
  const std::string aside = (d.parent_path().empty() ? fs::path(".") : d.parent_path()).string() + "/." +
                            d.filename().string() + ".old-" + std::to_string(::getpid());
  const bool had = fs::exists(d, ec);
  if (had) {
    fs::rename(d, aside, ec);
    if (ec) throw Error({dir_, ""}, "cannot replace the previous output: " + ec.message(), ErrorKind::output);
  }
  fs::rename(staging_, d, ec);
  if (ec) {
    std::error_code ec2;
    if (had) fs::rename(aside, d, ec2);  // put the previous results back
    throw Error({dir_, ""}, "cannot move the finished output into place: " + ec.message(), ErrorKind::output);
  }
  committed_ = true;
  if (had) fs::remove_all(aside, ec);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error({path, ""}, "cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace sbv
