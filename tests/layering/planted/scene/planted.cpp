// The layering's negative control: scene may not use trace.
#include <sbv/scene/scene.h>
#include <sbv/trace/reference.h>
