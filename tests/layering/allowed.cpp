// Built against sbv_scene only, including what scene may use: must compile.
#include <sbv/math/math.h>
#include <sbv/scene/scene.h>
#include <sbv/util/error.h>
