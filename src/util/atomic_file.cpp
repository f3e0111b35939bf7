#include <sbv/util/atomic_file.h>

#include <sbv/util/error.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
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

namespace {
// Whether `inner` is `outer` or below it, both made absolute and free of
// "..", links resolved as far as they exist.
bool same_or_below(const std::string& outer, const std::string& inner) {
  std::error_code ec;
  const fs::path o = fs::weakly_canonical(fs::absolute(outer, ec), ec);
  const fs::path i = fs::weakly_canonical(fs::absolute(inner, ec), ec);
  auto oe = o.end();
  if (!o.empty() && o.filename().empty()) --oe;  // a trailing "/"
  const auto mismatch = std::mismatch(o.begin(), oe, i.begin(), i.end());
  return mismatch.first == oe;
}
}  // namespace

// A function, not a global: the util objects are linked into libsbv.so and
// into the image module, and two definitions of one global are an ODR
// violation that ASan reports.
const char* output_marker() { return ".sbv-output"; }

void check_output_paths(const std::string& out_dir, const std::vector<std::string>& inputs,
                        const std::vector<std::pair<std::string, std::string>>& outputs) {
  for (const auto& [option, path] : outputs) {
    if (path.empty()) continue;
    for (const std::string& in : inputs)
      if (!in.empty() && same_or_below(path, in))
        throw Error({"", option}, "\"" + printable(path) + "\" is \"" + printable(in) +
                                      "\", which this run reads; writing it would destroy the input: name another file");
    if (!out_dir.empty() && same_or_below(out_dir, path))
      throw Error({"", option}, "\"" + printable(path) + "\" is inside --out \"" + printable(out_dir) +
                                    "\", which the run replaces whole when it finishes: write it outside that folder");
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw Error({"", option}, "\"" + printable(path) + "\" is a folder; expected a file name");
  }
}

OutputRun::OutputRun(const std::string& dir, const std::vector<std::string>& inputs, const std::string& run) : dir_(dir) {
  fs::path d(dir);
  if (d.filename().empty()) d = d.parent_path();  // "out/" -> "out"
  dir_ = d.string();
  std::error_code ec;
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    if (same_or_below(dir_, in))  // the folder itself or inside it
      throw Error({"", "out"}, "the folder \"" + printable(dir_) + "\" holds \"" + printable(in) +
                                      "\", which this run reads and its results would replace; write them to another folder");
  }
  // Only a folder sbv made is replaced: one that holds anything but its
  // marker is someone's, and stays as it is.
  if (fs::is_directory(d, ec) && !fs::is_empty(d, ec) && !fs::is_regular_file(d / output_marker(), ec))
    throw Error({"", "out"}, "the folder \"" + printable(dir_) + "\" is not empty and was not made by sbv (it has no " + output_marker() +
                                   "); sbv replaces only its own output folders: name a new or empty folder, or move this one away");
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
  // The marker, which also probes the file system: a read-only or full
  // one fails here, before any work.
  write_file_atomic(staging_ + "/" + output_marker(),
                    "This folder was written by sbv, which replaces it whole on its next run with this --out.\n" +
                        (run.empty() ? std::string() : run + "\n"));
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

int open_regular(const std::string& path, uint64_t max_bytes, uint64_t* size, std::string* why) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    *why = errno == ENOENT ? "no such file" : std::string("cannot open: ") + std::strerror(errno);
    return -1;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    *why = S_ISDIR(st.st_mode)    ? "is a folder, not a file"
           : S_ISFIFO(st.st_mode) ? "is not a regular file: a FIFO (named pipe)"
           : S_ISCHR(st.st_mode)  ? "is not a regular file: a character device"
           : S_ISBLK(st.st_mode)  ? "is not a regular file: a block device"
           : S_ISSOCK(st.st_mode) ? "is not a regular file: a socket"
                                  : "is not a regular file";
    return -1;
  }
  if (uint64_t(st.st_size) > max_bytes) {
    ::close(fd);
    *why = "holds " + std::to_string(uint64_t(st.st_size)) + " bytes, more than sbv's limit of " + std::to_string(max_bytes) +
           " bytes for it";
    return -1;
  }
  *size = uint64_t(st.st_size);
  return fd;
}

bool read_all(int fd, uint64_t size, std::vector<unsigned char>* out, std::string* why) {
  out->resize(size_t(size));
  size_t done = 0;
  while (done < out->size()) {
    const ssize_t n = ::read(fd, out->data() + done, out->size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *why = n < 0 ? std::string("read failed: ") + std::strerror(errno) : "file shrank while being read";
      return false;
    }
    done += size_t(n);
  }
  return true;
}

uint64_t check_input_file(const std::string& path, uint64_t max_bytes) {
  uint64_t size = 0;
  std::string why;
  const int fd = open_regular(path, max_bytes, &size, &why);
  if (fd < 0) throw Error({path, ""}, why);
  ::close(fd);
  return size;
}

std::string read_input_file(const std::string& path, uint64_t max_bytes) {
  uint64_t size = 0;
  std::string why;
  const int fd = open_regular(path, max_bytes, &size, &why);
  if (fd < 0) throw Error({path, ""}, why);
  std::vector<unsigned char> bytes;
  const bool ok = read_all(fd, size, &bytes, &why);
  ::close(fd);
  if (!ok) throw Error({path, ""}, why);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace sbv
