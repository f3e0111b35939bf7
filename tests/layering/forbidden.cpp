// Built against sbv_scene only: trace/reference.h is not reachable from
// it, so this file must not compile (tests/layering, the build's control).
#include <sbv/scene/scene.h>
#include <sbv/trace/reference.h>
