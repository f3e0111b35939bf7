// A 2D array of one value type per pixel, row 0 on top (the loop over its
// rows in bands is util/parallel.h).
#pragma once

#include <sbv/util/api.h>

#include <cstddef>
#include <vector>

namespace sbv {
SBV_API_BEGIN

template <class T>
struct Plane {
  int width = 0, height = 0;
  std::vector<T> data;  // row-major, width * height

  Plane() = default;
  Plane(int w, int h, const T& fill = T()) : width(w), height(h), data(size_t(w) * size_t(h), fill) {}

  // Resizes to w x h and fills, reusing the storage it already holds (a
  // renderer's targets are kept from frame to frame: no fresh pages).
  void reset(int w, int h, const T& fill = T()) {
    width = w;
    height = h;
    data.assign(size_t(w) * size_t(h), fill);
  }
  // Resizes without filling where the size is unchanged: for planes whose
  // every element the caller writes.
  void resize(int w, int h) {
    width = w;
    height = h;
    data.resize(size_t(w) * size_t(h));
  }

  size_t size() const { return data.size(); }
  size_t index(int x, int y) const { return size_t(y) * size_t(width) + size_t(x); }
  T& operator()(int x, int y) { return data[index(x, y)]; }
  const T& operator()(int x, int y) const { return data[index(x, y)]; }
  T* row(int y) { return data.data() + size_t(y) * size_t(width); }
  const T* row(int y) const { return data.data() + size_t(y) * size_t(width); }
};

SBV_API_END
}  // namespace sbv
