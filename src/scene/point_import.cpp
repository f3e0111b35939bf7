#include <sbv/scene/point_import.h>

#include <sbv/scene/gltf_safety.h>
#include <sbv/util/error.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace sbv {

// The SH band-0 constant: a Gaussian splat's base colour is 0.5 + C0 f_dc.
constexpr double kShC0 = 0.28209479177387814;

const std::vector<PointColumn>& point_columns() {
  static const std::vector<PointColumn> rows = {
      {"x, y, z", "POSITION", "the particle's centre (required)"},
      {"radius", "_SBV_RADIUS", "the radius, > 0"},
      {"scale_0, scale_1, scale_2", "_SBV_RADIUS",
       "a Gaussian splat's log standard deviations: radius = sigmas x exp((scale_0 + scale_1 + scale_2) / 3), the geometric mean "
       "sigma (--sigmas, default 3: the splat's 3-sigma extent)"},
      {"density", "_SBV_DENSITY", "extinction tau per unit length, >= 0"},
      {"opacity", "_SBV_DENSITY",
       "opacity alpha of a ray through the centre: tau = -ln(1 - alpha) / (2 radius), so that under the default density model "
       "(article: tau (1 - d/r)) the central chord has that opacity; alpha in [0, 1], or, with scale_0..2 (Gaussian splats), "
       "alpha = sigmoid(opacity); alpha is held below 1 - 1e-6"},
      {"albedo", "_SBV_ALBEDO", "single-scattering albedo in [0, 1]"},
      {"temperature", "_SBV_TEMPERATURE", "kelvin, > 0 (fire)"},
      {"red, green, blue", "COLOR_0",
       "colour, 0..255 for integer columns, else 0..1; without an albedo column the albedo is its Rec. 709 luminance (sbv's media "
       "scatter grey)"},
      {"f_dc_0, f_dc_1, f_dc_2", "COLOR_0", "a Gaussian splat's band-0 spherical harmonics: colour = 0.5 + 0.2821 f_dc, held to [0, 1]"},
  };
  return rows;
}

namespace {

// Where each recognised column is in a row (-1: absent).
struct ColumnMap {
  int x = -1, y = -1, z = -1, radius = -1, density = -1, opacity = -1, albedo = -1, temperature = -1;
  int scale[3] = {-1, -1, -1}, rgb[3] = {-1, -1, -1}, dc[3] = {-1, -1, -1};
  bool rgb_integer = false;
};

ColumnMap map_columns(const std::vector<std::string>& names, const std::vector<bool>& integer, const std::string& path,
                      const std::string& header, const PointDefaults& d, ImportedPoints* out) {
  ColumnMap m;
  const std::pair<const char*, int*> one[] = {{"x", &m.x}, {"y", &m.y}, {"z", &m.z}, {"radius", &m.radius}, {"density", &m.density},
                                              {"opacity", &m.opacity}, {"albedo", &m.albedo}, {"temperature", &m.temperature},
                                              {"scale_0", &m.scale[0]}, {"scale_1", &m.scale[1]}, {"scale_2", &m.scale[2]},
                                              {"red", &m.rgb[0]}, {"green", &m.rgb[1]}, {"blue", &m.rgb[2]},
                                              {"f_dc_0", &m.dc[0]}, {"f_dc_1", &m.dc[1]}, {"f_dc_2", &m.dc[2]}};
  for (size_t i = 0; i < names.size(); ++i) {
    bool known = false;
    for (const auto& [name, slot] : one)
      if (names[i] == name) {
        if (*slot >= 0) throw Error({path, header}, "the column \"" + names[i] + "\" appears twice");
        *slot = int(i), known = true;
      }
    if (!known) out->ignored.push_back(names[i]);
  }
  for (const auto& [c, n] : {std::pair{m.x, "x"}, {m.y, "y"}, {m.z, "z"}})
    if (c < 0) throw Error({path, header}, std::string("no column \"") + n + "\": expected x, y and z (sbv import --help lists the columns)");
  auto all_or_none = [&](const int* c, const char* what) {
    const int n = (c[0] >= 0) + (c[1] >= 0) + (c[2] >= 0);
    if (n != 0 && n != 3) throw Error({path, header}, std::string("expected all three of ") + what + " or none");
    return n == 3;
  };
  out->gaussian = all_or_none(m.scale, "scale_0, scale_1, scale_2");
  const bool rgb = all_or_none(m.rgb, "red, green, blue");
  all_or_none(m.dc, "f_dc_0, f_dc_1, f_dc_2");
  if (rgb) m.rgb_integer = integer[size_t(m.rgb[0])];
  if (m.radius >= 0 && out->gaussian) throw Error({path, header}, "both radius and scale_0..2: expected one of them");
  if (m.density >= 0 && m.opacity >= 0) throw Error({path, header}, "both density and opacity: expected one of them");
  if (m.radius < 0 && !out->gaussian && !(d.radius > 0))
    throw Error({path, header}, "no radius column (radius, or scale_0..2): give one, or --radius for every particle");
  if (m.density < 0 && m.opacity < 0 && !(d.density >= 0))
    throw Error({path, header}, "no density column (density or opacity): give one, or --density for every particle");
  if (d.kind == "fire" && m.temperature < 0 && !(d.temperature > 0))
    throw Error({path, header}, "fire needs a temperature column, or --temperature for every particle");
  // What each particle value comes from, for the command's report.
  auto& u = out->used;
  u.push_back("POSITION <- x, y, z");
  u.push_back(m.radius >= 0 ? "radius <- radius" : out->gaussian ? "radius <- sigmas x exp(mean of scale_0..2)" : "radius <- --radius");
  u.push_back(m.density >= 0 ? "density <- density"
              : m.opacity >= 0 ? (out->gaussian ? "density <- -ln(1 - sigmoid(opacity)) / (2 radius)" : "density <- -ln(1 - opacity) / (2 radius)")
                               : "density <- --density");
  const bool colour = rgb || m.dc[0] >= 0;
  if (colour) u.push_back(rgb ? "COLOR_0 <- red, green, blue" : "COLOR_0 <- 0.5 + 0.2821 f_dc_0..2");
  if (m.albedo >= 0) u.push_back("albedo <- albedo");
  else if (d.albedo >= 0) u.push_back("albedo <- --albedo");
  else if (colour) u.push_back("albedo <- Rec. 709 luminance of the colour");
  if (m.temperature >= 0) u.push_back("temperature <- temperature");
  else if (d.temperature > 0) u.push_back("temperature <- --temperature");
  return m;
}

// One row into the particles; `where` is "line N" or "vertex N".
void add_row(const ColumnMap& m, const double* v, bool gaussian, const PointDefaults& d, const std::string& path,
             const std::string& where, GltfBuilder::Particles* ps) {
  auto bad = [&](const char* column, double value, const char* expected) {
    std::ostringstream s;
    s << "column " << column << " is " << value << ": expected " << expected;
    throw Error({path, where}, s.str());
  };
  const vec3 p(v[m.x], v[m.y], v[m.z]);
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) bad("x, y or z", std::isfinite(p.x) ? (std::isfinite(p.y) ? p.z : p.y) : p.x, "a finite position");
  double r = d.radius;
  if (m.radius >= 0) r = v[m.radius];
  if (gaussian) {
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(v[m.scale[k]])) bad("scale_N", v[m.scale[k]], "a finite log standard deviation");
    r = d.sigmas * std::exp((v[m.scale[0]] + v[m.scale[1]] + v[m.scale[2]]) / 3.0);
  }
  if (!(std::isfinite(r) && r > 0)) bad(gaussian ? "scale_0..2 (as a radius)" : "radius", r, "a finite radius > 0");
  double tau = d.density;
  if (m.density >= 0) {
    tau = v[m.density];
    if (!(std::isfinite(tau) && tau >= 0)) bad("density", tau, "a finite density >= 0");
  } else if (m.opacity >= 0) {
    double a = v[m.opacity];
    if (gaussian) {
      if (std::isnan(a)) bad("opacity", a, "a number (a logit)");
      a = 1.0 / (1.0 + std::exp(-a));
    } else if (!(a >= 0 && a <= 1)) {
      bad("opacity", a, "an opacity in [0, 1]");
    }
    tau = -std::log1p(-std::min(a, 1.0 - 1e-6)) / (2.0 * r);
  }
  vec3 colour(-1.0);
  if (m.rgb[0] >= 0) {
    for (int k = 0; k < 3; ++k) {
      const double c = v[m.rgb[k]] / (m.rgb_integer ? 255.0 : 1.0);
      if (!(c >= 0 && c <= 1)) bad("red, green or blue", v[m.rgb[k]], m.rgb_integer ? "0..255" : "a colour in [0, 1]");
      colour[k] = c;
    }
  } else if (m.dc[0] >= 0) {
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(v[m.dc[k]])) bad("f_dc_N", v[m.dc[k]], "a finite coefficient");
      colour[k] = std::clamp(0.5 + kShC0 * v[m.dc[k]], 0.0, 1.0);
    }
  }
  double albedo = d.albedo;
  if (m.albedo >= 0) {
    albedo = v[m.albedo];
    if (!(albedo >= 0 && albedo <= 1)) bad("albedo", albedo, "an albedo in [0, 1]");
  } else if (albedo < 0 && colour.x >= 0) {
    albedo = 0.2126 * colour.x + 0.7152 * colour.y + 0.0722 * colour.z;
  }
  double temperature = d.temperature;
  if (m.temperature >= 0) {
    temperature = v[m.temperature];
    if (!(std::isfinite(temperature) && temperature > 0)) bad("temperature", temperature, "a temperature > 0 K");
  }
  ps->p.push_back(p), ps->r.push_back(r), ps->tau.push_back(tau);
  if (albedo >= 0) ps->albedo.push_back(albedo);
  if (colour.x >= 0) ps->color.push_back(colour);
  if (temperature > 0) ps->temperature.push_back(temperature);
}

std::string lower_trim(std::string s) {
  const size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  s = a == std::string::npos ? "" : s.substr(a, b - a + 1);
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool parse_number(const std::string& text, double* out) {
  const std::string t = lower_trim(text);
  if (t.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

// The file's bytes, read as the loader reads scene files: a regular file
// (a FIFO or device is refused without blocking) of at most `max_bytes`.
std::string read_all(const std::string& path, uint64_t max_bytes) {
  std::vector<unsigned char> bytes;
  std::string why;
  if (!read_scene_resource(path, "", true, max_bytes, &bytes, &why)) throw Error({path, ""}, "cannot be read: " + why);
  return std::string(bytes.begin(), bytes.end());
}

// ---- CSV --------------------------------------------------------------------

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> f;
  size_t a = 0;
  for (size_t b; (b = line.find(',', a)) != std::string::npos; a = b + 1) f.push_back(line.substr(a, b - a));
  f.push_back(line.substr(a));
  return f;
}

ImportedPoints read_csv(const std::string& path, const PointDefaults& d, const LoadLimits& limits) {
  const size_t max_points = limits.max_elements;
  ImportedPoints out;
  out.format = "csv";
  const std::string text = read_all(path, limits.max_file_bytes);
  std::istringstream in(text);
  std::string line;
  size_t n = 0;
  ColumnMap m;
  std::vector<std::string> names;
  std::vector<double> row;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = lower_trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> fields = split_csv(line);
    const std::string where = "line " + std::to_string(n);
    if (names.empty()) {
      for (const std::string& f : fields) {
        names.push_back(lower_trim(f));
        if (names.back().empty()) throw Error({path, where}, "the header has an empty column name (expected names such as x,y,z,radius)");
        double dummy;
        if (parse_number(f, &dummy)) throw Error({path, where}, "expected a header of column names (x,y,z,...), got the number " + lower_trim(f));
      }
      m = map_columns(names, std::vector<bool>(names.size(), false), path, where, d, &out);
      row.resize(names.size());
      continue;
    }
    if (fields.size() != names.size())
      throw Error({path, where}, "expected " + std::to_string(names.size()) + " fields as in the header, got " + std::to_string(fields.size()));
    for (size_t i = 0; i < fields.size(); ++i)
      if (!parse_number(fields[i], &row[i]))
        throw Error({path, where}, "column " + names[i] + ": \"" + printable(lower_trim(fields[i])) + "\" is not a number");
    if (out.particles.p.size() >= max_points) throw Error({path, where}, "more than " + std::to_string(max_points) + " points");
    add_row(m, row.data(), out.gaussian, d, path, where, &out.particles);
  }
  if (names.empty()) throw Error({path, "line 1"}, "empty: expected a header of column names (x,y,z,...) and one row per particle");
  if (out.particles.p.empty()) throw Error({path, "line " + std::to_string(n)}, "no rows after the header: expected one row per particle");
  return out;
}

// ---- PLY --------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  int type = 0;       // bytes of the value (1, 2, 4, 8)
  char kind = 'f';    // 'i' signed, 'u' unsigned, 'f' float
  bool list = false;
  int count_type = 0;  // a list's count: bytes
  char count_kind = 'u';
};
struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
};

bool ply_type(const std::string& t, int* bytes, char* kind) {
  static const std::pair<const char*, std::pair<int, char>> types[] = {
      {"char", {1, 'i'}},  {"int8", {1, 'i'}},   {"uchar", {1, 'u'}}, {"uint8", {1, 'u'}},   {"short", {2, 'i'}},  {"int16", {2, 'i'}},
      {"ushort", {2, 'u'}}, {"uint16", {2, 'u'}}, {"int", {4, 'i'}},   {"int32", {4, 'i'}},   {"uint", {4, 'u'}},   {"uint32", {4, 'u'}},
      {"float", {4, 'f'}}, {"float32", {4, 'f'}}, {"double", {8, 'f'}}, {"float64", {8, 'f'}}};
  for (const auto& [name, bk] : types)
    if (t == name) return *bytes = bk.first, *kind = bk.second, true;
  return false;
}

double ply_value(const unsigned char* p, int bytes, char kind, bool big) {
  unsigned char b[8];
  for (int i = 0; i < bytes; ++i) b[i] = big ? p[bytes - 1 - i] : p[i];
  switch (bytes * 4 + (kind == 'i' ? 0 : kind == 'u' ? 1 : 2)) {
    case 4: return double(int8_t(b[0]));
    case 5: return double(b[0]);
    case 8: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case 9: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case 16: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case 17: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case 18: { float v; std::memcpy(&v, b, 4); return v; }
    default: { double v; std::memcpy(&v, b, 8); return v; }
  }
}

ImportedPoints read_ply(const std::string& path, const PointDefaults& d, const LoadLimits& limits) {
  const size_t max_points = limits.max_elements;
  ImportedPoints out;
  const std::string text = read_all(path, limits.max_file_bytes);
  // Stage 1: the header, line by line.
  size_t pos = 0, line_no = 0;
  auto next_line = [&](std::string* line) {
    if (pos >= text.size()) return false;
    size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    *line = text.substr(pos, e - pos);
    if (!line->empty() && line->back() == '\r') line->pop_back();
    pos = e + 1, ++line_no;
    return true;
  };
  std::string line, format;
  if (!next_line(&line) || line != "ply") throw Error({path, "line 1"}, "expected a PLY file (its first line \"ply\")");
  std::vector<PlyElement> elements;
  bool ended = false;
  while (next_line(&line)) {
    std::istringstream s(line);
    std::string word;
    s >> word;
    const std::string where = "line " + std::to_string(line_no);
    if (word == "format") {
      std::string version;
      s >> format >> version;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        throw Error({path, where}, "format \"" + format + "\": expected ascii, binary_little_endian or binary_big_endian");
    } else if (word == "element") {
      PlyElement e;
      std::string count;
      s >> e.name >> count;
      double c;
      if (e.name.empty() || !parse_number(count, &c) || c < 0 || c != std::floor(c) || c > 1e15)
        throw Error({path, where}, "expected \"element NAME COUNT\"");
      e.count = uint64_t(c);
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw Error({path, where}, "a property before any element");
      PlyProperty p;
      std::string t;
      s >> t;
      if (t == "list") {
        std::string ct, it;
        s >> ct >> it >> p.name;
        p.list = true;
        if (!ply_type(ct, &p.count_type, &p.count_kind) || !ply_type(it, &p.type, &p.kind) || p.name.empty())
          throw Error({path, where}, "expected \"property list COUNT_TYPE ITEM_TYPE NAME\"");
      } else {
        s >> p.name;
        if (!ply_type(t, &p.type, &p.kind) || p.name.empty())
          throw Error({path, where}, "property type \"" + t + "\": expected char, uchar, short, ushort, int, uint, float or double (or their sized names)");
      }
      elements.back().props.push_back(p);
    } else if (word == "end_header") {
      ended = true;
      break;
    } else if (word != "comment" && word != "obj_info" && !word.empty()) {
      throw Error({path, where}, "unexpected \"" + printable(word) + "\" in the header (expected format, element, property, comment or end_header)");
    }
  }
  if (!ended) throw Error({path, "line " + std::to_string(line_no)}, "the header has no end_header");
  if (format.empty()) throw Error({path, "line 2"}, "no format line in the header");
  out.format = "ply (" + format + ")";
  const auto vertex = std::find_if(elements.begin(), elements.end(), [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == elements.end()) throw Error({path, "end_header"}, "no \"element vertex\": expected the points as vertices");
  if (vertex->count > max_points) throw Error({path, "element vertex"}, "holds " + std::to_string(vertex->count) + " points; sbv reads at most " + std::to_string(max_points));
  std::vector<std::string> names;
  std::vector<bool> integer;
  for (const PlyProperty& p : vertex->props) {
    if (p.list) throw Error({path, "element vertex"}, "the vertex property \"" + p.name + "\" is a list: expected one value per column");
    names.push_back(p.name), integer.push_back(p.kind != 'f');
  }
  const ColumnMap m = map_columns(names, integer, path, "element vertex", d, &out);
  std::vector<double> row(names.size());
  // Stage 2: the data, element by element, up to the vertices.
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  for (auto e = elements.begin(); e != elements.end() && e <= vertex; ++e) {
    const bool keep = e == vertex;
    for (uint64_t i = 0; i < e->count; ++i) {
      const std::string where = ascii ? "line " + std::to_string(line_no + 1) : e->name + " " + std::to_string(i);
      if (ascii) {
        if (!next_line(&line)) throw Error({path, where}, "the file ends: the header promises " + std::to_string(e->count) + " " + e->name + " rows, found " + std::to_string(i));
        std::istringstream s(line);
        std::string w;
        size_t k = 0;
        for (const PlyProperty& p : e->props) {
          uint64_t items = 1;
          if (p.list) {
            double c;
            if (!(s >> w) || !parse_number(w, &c) || c < 0) throw Error({path, where}, "the list " + p.name + " has no count");
            items = uint64_t(c);
          }
          for (uint64_t j = 0; j < items; ++j) {
            double v;
            if (!(s >> w)) throw Error({path, where}, "expected " + std::to_string(e->props.size()) + " values, the row ends at " + p.name);
            if (!parse_number(w, &v)) throw Error({path, where}, "property " + p.name + ": \"" + printable(w) + "\" is not a number");
            if (keep) row[k] = v;
          }
          ++k;
        }
        if (s >> w) throw Error({path, where}, "more values than the " + std::to_string(e->props.size()) + " properties of " + e->name);
      } else {
        size_t k = 0;
        for (const PlyProperty& p : e->props) {
          uint64_t items = 1;
          if (p.list) {
            if (pos + size_t(p.count_type) > text.size()) throw Error({path, where}, "the file ends inside the element");
            items = uint64_t(ply_value(reinterpret_cast<const unsigned char*>(text.data()) + pos, p.count_type, p.count_kind, big));
            pos += size_t(p.count_type);
          }
          if (items > (text.size() - std::min(pos, text.size())) / size_t(p.type) + 1 || pos + items * size_t(p.type) > text.size())
            throw Error({path, where}, "the file ends: the header promises " + std::to_string(e->count) + " " + e->name + " elements, " +
                                           std::to_string(text.size()) + " bytes hold fewer");
          if (keep) row[k] = ply_value(reinterpret_cast<const unsigned char*>(text.data()) + pos, p.type, p.kind, big);
          pos += size_t(items) * size_t(p.type);
          ++k;
        }
      }
      if (keep) add_row(m, row.data(), out.gaussian, d, path, where, &out.particles);
    }
  }
  if (out.particles.p.empty()) throw Error({path, "element vertex"}, "holds no points");
  return out;
}

}  // namespace

ImportedPoints read_points(const std::string& path, const PointDefaults& defaults, const LoadLimits& limits) {
  std::string ext = path.substr(path.find_last_of('.') == std::string::npos ? path.size() : path.find_last_of('.'));
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".ply") return read_ply(path, defaults, limits);
  if (ext == ".csv") return read_csv(path, defaults, limits);
  throw Error({path, ""}, "expected a .ply or .csv file of points");
}

}  // namespace sbv
