// Colour-mapped error images for people: a heatmap with a legend strip
// (colour bar, its scale and a label) drawn into the PNG itself.
#pragma once

#include <string>
#include <vector>

namespace sbv {

// Writes `values` (w x h, row-major) mapped from [0, vmax] through an
// inferno-like colour map (NaN/Inf magenta), with a 28-pixel legend below:
// the bar, "0" and vmax at its ends, and `label` (upper-case letters,
// digits and . - + / : ( ) %). Atomic.
enum class ColourMap {
  inferno_like,  // six stops from black to pale yellow
  magma,         // OpenImageIO's magma (ImageBufAlgo::color_map), as ꟻLIP maps are shown
};
void write_heatmap_png(const std::string& path, const std::vector<double>& values, int w, int h, double vmax,
                       const std::string& label, ColourMap map = ColourMap::inferno_like);

}  // namespace sbv
