// Built against sbv_scene only, including what scene may use: must compile.
#include "math/math.h"
#include "scene/scene.h"
#include "util/error.h"
