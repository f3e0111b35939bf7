// A block lost on purpose when this library loads: preloaded into a GL
// process under the GL tests' leak suppressions (cli.gl_leak_check_is_live),
// LeakSanitizer must still report it, since it lies outside the driver
// libraries that lsan_gl.supp names.
#include <cstdlib>

namespace {
__attribute__((constructor)) void lose_a_block() {
  void* volatile p = std::malloc(77);
  p = nullptr;
}
}  // namespace
