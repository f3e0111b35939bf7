// Built against sbv_scene only: trace/reference.h is not reachable from
// it, so this file must not compile (tests/layering, the build's control).
#include "scene/scene.h"
#include "trace/reference.h"
