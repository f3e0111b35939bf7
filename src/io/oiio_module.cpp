// The image IO that needs OpenImageIO, built as a module (libsbv_oiio.so)
// that sbv loads on the first image it reads or writes (io/image_backend.h):
// a command that touches no image, such as `sbv --help` or `sbv info`,
// never loads OpenImageIO and its few hundred libraries.
#include <sbv/io/image_backend.h>
#include <sbv/io/image_io.h>

#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace sbv {
namespace {

void oiio_write_exr(const std::string& path, const ChannelImage& img, const ExrProvenance* prov) {
  write_atomic_with(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw Error({path, ""}, "cannot create an EXR writer: " + OIIO::geterror(), ErrorKind::output);
    OIIO::ImageSpec spec(img.width, img.height, int(img.names.size()), OIIO::TypeDesc::FLOAT);
    spec.channelnames = img.names;
    spec.alpha_channel = -1;
    for (size_t i = 0; i < img.names.size(); ++i)
      if (img.names[i] == "A") spec.alpha_channel = int(i);
    // Run-length: the float channels compress little with zlib at any level
    // (an error image by 7 %, a render by a third), and deflating them was
    // a tenth of validate's CPU time. RLE keeps most of that third (the
    // runs of empty sky and untouched channels) at a quarter of the cost:
    // the 4-frame flythrough at 512 x 512 writes its pictures in 0.73 s
    // instead of 1.72 s (zlib level 1) for 98 MB instead of 77 MB.
    spec.attribute("compression", "rle");
    spec.attribute("Software", prov ? "sbv " + prov->version : std::string("sbv"));
    spec.attribute("DateTime", "");  // no timestamp: same inputs, same bytes
    if (prov) {
      // OpenEXR's standard worldToCamera and worldToNDC (row vectors, as
      // Imath's M44f stores them: the transpose of the column-major glm
      // matrices), and what made the image.
      float w2c[16], w2n[16];
      for (int i = 0; i < 16; ++i) {
        w2c[i] = prov->world_to_camera[i];
        w2n[i] = prov->world_to_ndc[i];
      }
      spec.attribute("worldtocamera", OIIO::TypeMatrix, w2c);
      spec.attribute("worldToNDC", OIIO::TypeMatrix, w2n);
      spec.attribute("sbv:scene", prov->scene);
      spec.attribute("sbv:camera", prov->camera);
      spec.attribute("sbv:time", float(prov->time));
      spec.attribute("sbv:version", prov->version);
      spec.attribute("sbv:options", prov->options);
      spec.attribute("sbv:build", prov->build);
      if (!prov->scene_hash.empty()) spec.attribute("sbv:scene_hash", prov->scene_hash);
      if (!prov->cache_key.empty()) spec.attribute("sbv:cache_key", prov->cache_key);
    }
    if (!out->open(tmp, spec)) throw Error({path, ""}, "cannot open for writing: " + out->geterror(), ErrorKind::output);
    if (!out->write_image(OIIO::TypeDesc::FLOAT, img.data.data())) throw Error({path, ""}, "write failed: " + out->geterror(), ErrorKind::output);
    if (!out->close()) throw Error({path, ""}, "close failed: " + out->geterror(), ErrorKind::output);
  });
}

void oiio_write_exr_parts(const std::string& path, const std::vector<std::pair<std::string, ChannelImage>>& parts) {
  write_atomic_with(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out || !out->supports("multiimage")) throw Error({path, ""}, "cannot create a multi-part EXR writer: " + OIIO::geterror(), ErrorKind::output);
    std::vector<OIIO::ImageSpec> specs;
    for (const auto& [name, img] : parts) {
      OIIO::ImageSpec spec(img.width, img.height, int(img.names.size()), OIIO::TypeDesc::FLOAT);
      spec.channelnames = img.names;
      spec.alpha_channel = -1;
      spec.attribute("oiio:subimagename", name);
      spec.attribute("compression", "rle");  // as oiio_write_exr
      spec.attribute("DateTime", "");
      specs.push_back(spec);
    }
    if (!out->open(tmp, int(specs.size()), specs.data())) throw Error({path, ""}, "cannot open for writing: " + out->geterror(), ErrorKind::output);
    for (size_t i = 0; i < parts.size(); ++i) {
      if (i > 0 && !out->open(tmp, specs[i], OIIO::ImageOutput::AppendSubimage))
        throw Error({path, ""}, "cannot append part: " + out->geterror(), ErrorKind::output);
      if (!out->write_image(OIIO::TypeDesc::FLOAT, parts[i].second.data.data())) throw Error({path, ""}, "write failed: " + out->geterror(), ErrorKind::output);
    }
    if (!out->close()) throw Error({path, ""}, "close failed: " + out->geterror(), ErrorKind::output);
  });
}

ChannelImage oiio_read_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error({path, ""}, "cannot read image: " + OIIO::geterror());
  ChannelImage img;
  // Every part (subimage) of a multi-part file; the channels of a named
  // part are PART.CHANNEL (an unnamed part of several is "partN").
  std::vector<std::vector<float>> parts;
  int nparts = 0;
  while (in->seek_subimage(nparts, 0)) ++nparts;
  for (int part = 0; part < nparts; ++part) {
    if (!in->seek_subimage(part, 0)) throw Error({path, ""}, "cannot read part " + std::to_string(part) + ": " + in->geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.width > 65536 || spec.height > 65536)
      throw Error({path, ""}, "image size " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + " is not supported");
    // sbv compares whole frames pixel for pixel: a data window that is
    // not the display window (an offset or a crop) is refused, not shifted.
    if (spec.x != spec.full_x || spec.y != spec.full_y || spec.width != spec.full_width || spec.height != spec.full_height)
      throw Error({path, "data window"},
                  "(" + std::to_string(spec.x) + ", " + std::to_string(spec.y) + ") to (" + std::to_string(spec.x + spec.width - 1) + ", " +
                      std::to_string(spec.y + spec.height - 1) + ") is not the display window (" + std::to_string(spec.full_x) + ", " +
                      std::to_string(spec.full_y) + ") to (" + std::to_string(spec.full_x + spec.full_width - 1) + ", " +
                      std::to_string(spec.full_y + spec.full_height - 1) +
                      "); sbv checks whole frames: write the data window as the whole display window (oiiotool IN --fullpixels -o OUT)");
    if (part == 0) {
      img.width = spec.width;
      img.height = spec.height;
    } else if (spec.width != img.width || spec.height != img.height) {
      throw Error({path, "part " + std::to_string(part)}, "its size differs from the first part's");
    }
    const std::string pname = spec.get_string_attribute("oiio:subimagename", nparts > 1 ? "part" + std::to_string(part) : "");
    for (const std::string& c : spec.channelnames) img.names.push_back(pname.empty() ? c : pname + "." + c);
    parts.emplace_back(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    if (!in->read_image(part, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, parts.back().data()))
      throw Error({path, ""}, "cannot decode image: " + in->geterror());
  }
  in->close();
  const size_t n = size_t(img.width) * size_t(img.height), nch = img.names.size();
  img.data.resize(n * nch);
  size_t c0 = 0;
  for (const auto& p : parts) {
    const size_t pc = p.size() / n;
    for (size_t i = 0; i < n; ++i)
      for (size_t c = 0; c < pc; ++c) img.data[i * nch + c0 + c] = p[i * pc + c];
    c0 += pc;
  }
  return img;
}

std::string oiio_image_attribute(const std::string& path, const std::string& name) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error({path, ""}, "cannot read image: " + OIIO::geterror());
  const OIIO::ParamValue* p = in->spec().find_attribute(name);
  return p ? in->spec().metadata_val(*p) : std::string();
}

void oiio_write_png_rgb8(const std::string& path, int width, int height, const std::vector<uint8_t>& px, const std::string& description) {
  write_atomic_with(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw Error({path, ""}, "cannot create a PNG writer: " + OIIO::geterror(), ErrorKind::output);
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("png:compressionLevel", 1);  // previews: fast over small
    if (!description.empty()) spec.attribute("ImageDescription", description);
    if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, px.data()) || !out->close())
      throw Error({path, ""}, "cannot write PNG: " + out->geterror(), ErrorKind::output);
  });
}

// OpenImageIO's colour map `name` (ImageBufAlgo::color_map), sampled at 256 levels.
std::vector<uint8_t> oiio_colour_map_lut(const char* name) {
  OIIO::ImageBuf ramp(OIIO::ImageSpec(256, 1, 1, OIIO::TypeDesc::FLOAT));
  for (int i = 0; i < 256; ++i) {
    const float v = float(i) / 255.0f;
    ramp.setpixel(i, 0, &v);
  }
  // One thread: 256 pixels need no pool.
  const OIIO::ImageBuf mapped = OIIO::ImageBufAlgo::color_map(ramp, 0, name, OIIO::ROI(), 1);
  if (mapped.has_error()) throw Error({"", "colour_map"}, std::string("OpenImageIO has no colour map ") + name + ": " + mapped.geterror());
  std::vector<uint8_t> out(256 * 3);
  for (int i = 0; i < 256; ++i) {
    float c[3] = {0, 0, 0};
    mapped.getpixel(i, 0, c, 3);
    for (int k = 0; k < 3; ++k) out[size_t(i) * 3 + size_t(k)] = uint8_t(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255.0f));
  }
  return out;
}

const char* oiio_library_version() { return "OpenImageIO " OIIO_VERSION_STRING; }

const ImageBackend kBackend = {kImageBackendVersion, oiio_write_exr, oiio_write_exr_parts, oiio_read_image, oiio_image_attribute,
                               oiio_write_png_rgb8, oiio_colour_map_lut, oiio_library_version};

}  // namespace
}  // namespace sbv

extern "C" __attribute__((visibility("default"))) const sbv::ImageBackend* sbv_image_backend() { return &sbv::kBackend; }
