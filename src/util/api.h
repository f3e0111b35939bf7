// What libsbv.so exports. The library is compiled with hidden symbols
// (src/CMakeLists.txt); a public header declares its API between
// SBV_API_BEGIN and SBV_API_END, which give those declarations default
// visibility. Everything else, sbv's internals and the Embree, TBB,
// TinyGLTF and OpenImageIO code inside the library, stays hidden (test
// api.symbols lists the exports).
#pragma once

#if defined(__GNUC__) || defined(__clang__)
#define SBV_API_BEGIN _Pragma("GCC visibility push(default)")
#define SBV_API_END _Pragma("GCC visibility pop")
#else
#define SBV_API_BEGIN
#define SBV_API_END
#endif
