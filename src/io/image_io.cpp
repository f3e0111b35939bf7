#include "io/image_io.h"

#include "util/atomic_file.h"
#include "util/error.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace sbv {

void write_exr(const std::string& path, const ChannelImage& img) {
  write_atomic_with(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw Error({path, ""}, "cannot create an EXR writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(img.width, img.height, int(img.names.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames = img.names;
    spec.alpha_channel = -1;
    for (size_t i = 0; i < img.names.size(); ++i)
      if (img.names[i] == "A") spec.alpha_channel = int(i);
    spec.attribute("compression", "zip");
    spec.attribute("Software", "sbv");
    spec.attribute("DateTime", "");  // no timestamp: same inputs, same bytes
    if (!out->open(tmp, spec)) throw Error({path, ""}, "cannot open for writing: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, img.data.data())) throw Error({path, ""}, "write failed: " + out->geterror());
    if (!out->close()) throw Error({path, ""}, "close failed: " + out->geterror());
  });
}

ChannelImage read_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error({path, ""}, "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.width > 65536 || spec.height > 65536)
    throw Error({path, ""}, "image size " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " is not supported");
  ChannelImage img;
  img.width = spec.width;
  img.height = spec.height;
  img.names = spec.channelnames;
  img.data.resize(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.data.data()))
    throw Error({path, ""}, "cannot decode image: " + in->geterror());
  in->close();
  return img;
}

float linear_to_srgb(float c) {
  if (!(c > 0.0f)) return 0.0f;
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

void write_png_srgb(const std::string& path, int width, int height, const std::vector<float>& rgb) {
  std::vector<uint8_t> px(size_t(width) * size_t(height) * 3);
  for (size_t i = 0; i < px.size(); ++i) {
    const float e = std::clamp(linear_to_srgb(rgb[i]), 0.0f, 1.0f);
    px[i] = uint8_t(std::lround(e * 255.0f));
  }
  write_atomic_with(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw Error({path, ""}, "cannot create a PNG writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("png:compressionLevel", 1);  // previews: fast over small
    if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, px.data()) || !out->close())
      throw Error({path, ""}, "cannot write PNG: " + out->geterror());
  });
}

}  // namespace sbv
