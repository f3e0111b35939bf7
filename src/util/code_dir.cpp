#include <sbv/util/code_dir.h>

#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include <filesystem>

namespace sbv {

namespace {
// The folder part of a file path ("." for a bare name).
std::string folder_of(const std::string& p) {
  const size_t slash = p.rfind('/');
  return slash == std::string::npos ? "." : p.substr(0, slash);
}
}  // namespace

std::string executable_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  return n <= 0 ? "." : folder_of(std::string(buf, size_t(n)));
}

std::string code_dir() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<const void*>(&code_dir), &info) || !info.dli_fname) return executable_dir();
  return folder_of(std::filesystem::path(info.dli_fname).lexically_normal().string());
}

}  // namespace sbv
