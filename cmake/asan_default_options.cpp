// Defaults for the AddressSanitizer runtime, compiled into every target of
// an SBV_SANITIZE build (CMakeLists.txt adds it to sbv_warnings). Options
// set in ASAN_OPTIONS still win, flag by flag.
//
// intercept_tls_get_addr=0: up to GCC 13 the runtime's __tls_get_addr
// interceptor takes a dynamic TLS block whose start lies 16 bytes past a
// page boundary for a pre-2.25 glibc block with a header, and reads the two
// words before it as a range. The leak checker then scans that range at exit
// and its stop-the-world tracer faults ("Tracer caught signal 11"), now and
// then, with no leak in sight. Without the interceptor the tracer still scans
// every thread's static TLS, and the leak check stays on.
//
// Weak and visible: every library of the build holds a copy (libsbv.so is
// made of their objects), and the runtime must find one.
extern "C" __attribute__((weak, visibility("default"))) const char* __asan_default_options() { return "intercept_tls_get_addr=0"; }
