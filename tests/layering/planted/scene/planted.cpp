// The layering's negative control: scene may not use trace.
#include "scene/scene.h"
#include "trace/reference.h"
