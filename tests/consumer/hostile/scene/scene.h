// The consumer's own scene/scene.h, on its include path before sbv's:
// sbv's headers must never pick it up (they include <sbv/scene/scene.h>).
#pragma once

namespace consumer {
struct Scene {
  int mine = 42;
};
}  // namespace consumer
