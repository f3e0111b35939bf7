// libsbv.so: the modules' objects are linked in whole (src/CMakeLists.txt);
// this file only proves that the public header compiles on its own.
#include <sbv/sbv.h>
