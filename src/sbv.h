// sbv's public API, in one include (README: "The C++ API"): load a glTF
// scene, render its exact reference and the splatting renderer, compare
// images, check another renderer's EXRs, run the validator. Errors are
// sbv::Error, with the file and JSON pointer or option they concern.
//
//   find_package(sbv REQUIRED)
//   target_link_libraries(my_tests PRIVATE sbv::sbv)
//   #include <sbv/sbv.h>
#pragma once

#include "io/image_io.h"
#include "app/check.h"
#include "metrics/metrics.h"
#include "app/validation.h"
#include "scene/camera.h"
#include "scene/gltf_load.h"
#include "scene/scene.h"
#include "scene/scene_info.h"
#include "splat/splat.h"
#include "trace/reference.h"
#include "util/error.h"
#include "util/image.h"
#include "util/run_limits.h"
#include "util/version.h"
