// What the HTML pages share (report/, and the metric groups' report
// sections): escaping and number formatting.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

namespace sbv::html {

// Text made safe for HTML and SVG element content and attribute values.
inline std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

// The name ꟻLIP in HTML: its first letter is U+A7FB, which common fonts
// (Debian's DejaVu, Chromium's fallbacks) lack, so it is an F mirrored by
// CSS (the page's style has .mirror).
constexpr const char* kFlip = "<span class=\"mirror\">F</span>LIP";
constexpr const char* kMirrorStyle = ".mirror{display:inline-block;transform:scaleX(-1)}";

// A JSON value as table text: null as a dash, 4 decimals or 4 significant
// digits in exponent form.
inline std::string num(const nlohmann::json& v) {
  if (v.is_null()) return "&ndash;";
  if (v.is_string()) return esc(v.get<std::string>());
  if (!v.is_number()) return esc(v.dump());
  char b[32];
  const double x = v.get<double>();
  if (v.is_number_integer()) std::snprintf(b, sizeof b, "%lld", (long long)v.get<long long>());
  else if (x == 0.0) return "0";
  else std::snprintf(b, sizeof b, std::abs(x) >= 1e-3 && std::abs(x) < 1e5 ? "%.4f" : "%.3e", x);
  return b;
}

// Standard base64 (RFC 4648, with padding), for data: URIs.
inline std::string base64(const std::string& bytes) {
  static const char* const k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned a = static_cast<unsigned char>(bytes[i]);
    const unsigned b = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0u;
    const unsigned c = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0u;
    const unsigned v = (a << 16) | (b << 8) | c;
    o += k[(v >> 18) & 63];
    o += k[(v >> 12) & 63];
    o += i + 1 < bytes.size() ? k[(v >> 6) & 63] : '=';
    o += i + 2 < bytes.size() ? k[v & 63] : '=';
  }
  return o;
}

}  // namespace sbv::html
