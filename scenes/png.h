// A minimal PNG writer for the scene generator: 8-bit greyscale, the image
// data in stored (uncompressed) deflate blocks, so the bytes depend on the
// pixels alone and the generator's output is the same on every machine.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace sbv::scenes {

inline uint32_t png_crc32(const std::string& data) {
  uint32_t c = 0xffffffffu;
  for (unsigned char b : data) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

inline void png_put32(std::string& s, uint32_t v) {
  for (int k = 3; k >= 0; --k) s.push_back(char((v >> (8 * k)) & 0xffu));
}

inline void png_chunk(std::string& out, const char* type, const std::string& data) {
  png_put32(out, uint32_t(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  png_put32(out, png_crc32(body));
}

// `grey`: width x height bytes, row 0 on top.
inline std::string png_grey8(int width, int height, const std::vector<uint8_t>& grey) {
  std::string out = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  png_put32(ihdr, uint32_t(width));
  png_put32(ihdr, uint32_t(height));
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);  // 8 bits, greyscale, deflate, no filter, no interlace
  png_chunk(out, "IHDR", ihdr);
  // Scanlines, each with filter byte 0.
  std::string raw;
  for (int y = 0; y < height; ++y) {
    raw.push_back('\0');
    raw.append(reinterpret_cast<const char*>(grey.data()) + size_t(y) * size_t(width), size_t(width));
  }
  // zlib: header 0x78 0x01, stored blocks of at most 65535 bytes, Adler-32.
  std::string z = "\x78\x01";
  for (size_t at = 0; at < raw.size() || at == 0; at += 65535) {
    const size_t n = std::min<size_t>(65535, raw.size() - at);
    z.push_back(at + n >= raw.size() ? '\x01' : '\x00');
    z.push_back(char(n & 0xffu));
    z.push_back(char(n >> 8));
    z.push_back(char(~n & 0xffu));
    z.push_back(char((~n >> 8) & 0xffu));
    z.append(raw, at, n);
    if (raw.empty()) break;
  }
  uint32_t a = 1, b = 0;
  for (unsigned char c : raw) {
    a = (a + c) % 65521u;
    b = (b + a) % 65521u;
  }
  png_put32(z, (b << 16) | a);
  png_chunk(out, "IDAT", z);
  png_chunk(out, "IEND", "");
  return out;
}

}  // namespace sbv::scenes
