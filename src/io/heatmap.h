// Colour-mapped error images for people: values through one of
// OpenImageIO's perceptual colour maps on a stated scale (linear, or log
// over some decades below its top), the scale's legend a colour bar image
// that the HTML report labels.
#pragma once

#include <string>
#include <vector>

namespace sbv {

enum class ColourMap { inferno, magma, viridis };
const char* to_string(ColourMap m);  // OpenImageIO's name

// What a colour means: [0, max] linearly (decades = 0), or log10 of the
// value over [max 10^-decades, max] (smaller values take the map's first
// colour). Values above max take its last colour.
struct HeatScale {
  double max = 1.0;
  int decades = 0;
};
// The value's place in [0, 1] on the scale (NaN for a non-finite value).
double heat_position(double v, const HeatScale& s);

// Writes `values` (w x h, row-major) through `map` on `scale`, non-finite
// values magenta; `description` goes into the PNG's ImageDescription.
// Atomic.
void write_heatmap_png(const std::string& path, const std::vector<double>& values, int w, int h, const HeatScale& scale,
                       ColourMap map, const std::string& description);

// The map's colour bar, 256 x 12, left = 0: the legend the report labels.
void write_colour_bar_png(const std::string& path, ColourMap map);

}  // namespace sbv
