// sbv's public API, in one include (docs/api.md): load a glTF
// scene, render its exact reference and the splatting renderer, compare
// images, check another renderer's EXRs, run the validator, make
// baselines and compare runs. Errors are sbv::Error, with the file and
// JSON pointer or option they concern.
//
//   find_package(sbv REQUIRED)
//   target_link_libraries(my_tests PRIVATE sbv::sbv)
//   #include <sbv/sbv.h>
#pragma once

#include <sbv/app/baseline.h>
#include <sbv/app/check.h>
#include <sbv/app/merge.h>
#include <sbv/app/validation.h>
#include <sbv/io/image_io.h>
#include <sbv/metrics/metrics.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/camera_export.h>
#include <sbv/scene/gltf_load.h>
#include <sbv/scene/scene.h>
#include <sbv/scene/scene_info.h>
#include <sbv/splat/splat.h>
#include <sbv/trace/reference.h>
#include <sbv/util/data_dir.h>
#include <sbv/util/error.h>
#include <sbv/util/image.h>
#include <sbv/util/run_limits.h>
#include <sbv/util/version.h>
