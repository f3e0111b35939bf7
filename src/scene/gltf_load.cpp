#include <sbv/scene/gltf_load.h>

#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_safety.h>
#include <sbv/util/error.h>

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace sbv {
namespace {

std::string idx_path(const std::string& base, size_t i) { return base + "/" + std::to_string(i); }

// The two spellings of the particle schema (docs/scenes.md, "Particle schema"): the
// SBV_particles extension, with its attributes named under it and its
// parameters in the primitive's extensions.SBV_particles, and the older
// form in extras with plain underscore attributes, still read (with a
// warning) for a deprecation period.
struct ParticleSchema {
  bool extension;      // the SBV_particles extension (else the extras form)
  const char* label;   // the parameters object as messages name it
  const char* params;  // where the parameters object is, below the primitive
  const char* radius;
  const char* density;
  const char* albedo;
  const char* temperature;
  const char* detail;
};
const ParticleSchema kExtensionSchema{true, "SBV_particles", "/extensions/SBV_particles", "_SBV_RADIUS", "_SBV_DENSITY", "_SBV_ALBEDO",
                                      "_SBV_TEMPERATURE", "_SBV_DETAIL"};
const ParticleSchema kExtrasSchema{false, "extras", "/extras", "_RADIUS", "_DENSITY", "_ALBEDO", "_TEMPERATURE", "_DETAIL"};

// Object-space coordinates beyond this are refused: they cannot be placed
// for float traversal or rasterisation (docs/bad-input.md).
constexpr double kMaxVertexCoordinate = 1e15;

// A number as the file gave it (shortest round-trip form, not an int cast).
std::string format_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// Extensions that sbv understands well enough to honour when required.
struct Loader {
  const std::string& file;
  const LoadLimits& limits;
  const tinygltf::Model& model;
  Scene& scene;

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw Error({file, path}, what);
  }

  // ---- accessors -------------------------------------------------------

  static int component_size(int type) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_BYTE:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
      case TINYGLTF_COMPONENT_TYPE_SHORT:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
      default: return 0;
    }
  }
  static int type_components(int type) {
    switch (type) {
      case TINYGLTF_TYPE_SCALAR: return 1;
      case TINYGLTF_TYPE_VEC2: return 2;
      case TINYGLTF_TYPE_VEC3: return 3;
      case TINYGLTF_TYPE_VEC4: return 4;
      case TINYGLTF_TYPE_MAT2: return 4;
      case TINYGLTF_TYPE_MAT3: return 9;
      case TINYGLTF_TYPE_MAT4: return 16;
      default: return 0;
    }
  }

  static double read_component(const unsigned char* p, int ctype, bool normalized) {
    switch (ctype) {
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v; std::memcpy(&v, p, 1);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
        uint8_t v; std::memcpy(&v, p, 1);
        return normalized ? v / 255.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v; std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v; std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v; std::memcpy(&v, p, 4);
        return normalized ? v / 4294967295.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v; std::memcpy(&v, p, 4);
        return v;
      }
    }
    return 0.0;
  }

  // Returns a pointer to `count` elements of `elem` bytes at `offset` in
  // buffer view `bv` with the given stride, after checking every bound.
  const unsigned char* view_bytes(int bv, size_t offset, size_t count, size_t elem, size_t stride,
                                  const std::string& path) const {
    if (bv < 0 || bv >= int(model.bufferViews.size()))
      fail(path, "bufferView " + std::to_string(bv) + " does not exist (" +
                     std::to_string(model.bufferViews.size()) + " buffer views)");
    const auto& view = model.bufferViews[bv];
    const std::string vpath = idx_path("/bufferViews", size_t(bv));
    if (view.buffer < 0 || view.buffer >= int(model.buffers.size()))
      fail(vpath + "/buffer", "buffer " + std::to_string(view.buffer) + " does not exist");
    const auto& buf = model.buffers[view.buffer];
    if (view.byteOffset > buf.data.size() || view.byteLength > buf.data.size() - view.byteOffset)
      fail(vpath + "/byteLength", "buffer view needs bytes [" + std::to_string(view.byteOffset) + ", " +
                                      std::to_string(view.byteOffset + view.byteLength) + ") but buffer " +
                                      std::to_string(view.buffer) + " holds " +
                                      std::to_string(buf.data.size()) + " bytes");
    if (count == 0) return buf.data.data() + view.byteOffset;
    // offset + stride*(count-1) + elem <= byteLength, without overflow.
    const size_t len = view.byteLength;
    if (offset > len || elem > len - offset || (count - 1) > (len - offset - elem) / stride)
      fail(path, "needs " + std::to_string(count) + " elements of " + std::to_string(elem) +
                     " bytes (stride " + std::to_string(stride) + ") from offset " + std::to_string(offset) +
                     " but bufferView " + std::to_string(bv) + " holds " + std::to_string(len) + " bytes");
    return buf.data.data() + view.byteOffset + offset;
  }

  // Reads accessor `index` as doubles, `ncomp` per element, sparse
  // substitution and normalisation applied. `use` names the referrer for
  // messages; `types` lists the accepted accessor types.
  std::vector<double> read_accessor(int index, const std::string& use, std::initializer_list<int> types,
                                    int* ncomp_out) const {
    if (index < 0 || index >= int(model.accessors.size()))
      fail(use, "accessor " + std::to_string(index) + " does not exist (" +
                    std::to_string(model.accessors.size()) + " accessors)");
    const auto& acc = model.accessors[index];
    const std::string path = idx_path("/accessors", size_t(index));
    if (std::find(types.begin(), types.end(), acc.type) == types.end())
      fail(path + "/type", "accessor type is not one that " + use + " accepts");
    const int ncomp = type_components(acc.type);
    const int csize = component_size(acc.componentType);
    if (ncomp == 0) fail(path + "/type", "unknown accessor type");
    if (csize == 0) fail(path + "/componentType", "unknown componentType " + std::to_string(acc.componentType));
    if (acc.count == 0) fail(path + "/count", "expected count >= 1");
    if (acc.count > limits.max_elements)
      fail(path + "/count", "count " + std::to_string(acc.count) + " exceeds sbv's limit of " +
                                std::to_string(limits.max_elements) + " elements");
    const size_t elem = size_t(ncomp) * size_t(csize);
    std::vector<double> out;
    if (acc.bufferView >= 0) {
      if (acc.bufferView >= int(model.bufferViews.size()))
        fail(path + "/bufferView", "bufferView " + std::to_string(acc.bufferView) + " does not exist (" +
                                       std::to_string(model.bufferViews.size()) + " buffer views)");
      const auto& view = model.bufferViews[size_t(acc.bufferView)];
      size_t stride = elem;
      if (view.byteStride != 0) {
        stride = view.byteStride;
        if (stride < elem || stride % size_t(csize) != 0)
          fail(idx_path("/bufferViews", size_t(acc.bufferView)) + "/byteStride",
               "byteStride " + std::to_string(stride) + " is smaller than the element (" + std::to_string(elem) +
                   " bytes) or not a multiple of the component size");
      }
      const unsigned char* p = view_bytes(acc.bufferView, acc.byteOffset, acc.count, elem, stride, path + "/count");
      out.resize(acc.count * size_t(ncomp));
      for (size_t i = 0; i < acc.count; ++i)
        for (int c = 0; c < ncomp; ++c)
          out[i * ncomp + c] = read_component(p + i * stride + size_t(c) * csize, acc.componentType, acc.normalized);
    } else {
      out.assign(acc.count * size_t(ncomp), 0.0);  // glTF: no bufferView means zeros
    }
    if (acc.sparse.isSparse) {
      const std::string spath = path + "/sparse";
      const int n = acc.sparse.count;
      if (n < 1 || size_t(n) > acc.count)
        fail(spath + "/count", "expected 1 <= count <= " + std::to_string(acc.count));
      const int ictype = acc.sparse.indices.componentType;
      const int isize = ictype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || ictype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
                                ictype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT
                            ? component_size(ictype)
                            : 0;
      if (isize == 0) fail(spath + "/indices/componentType", "expected an unsigned integer component type");
      const unsigned char* ip = view_bytes(acc.sparse.indices.bufferView, size_t(std::max(0, acc.sparse.indices.byteOffset)),
                                           size_t(n), size_t(isize), size_t(isize), spath + "/indices");
      const unsigned char* vp = view_bytes(acc.sparse.values.bufferView, size_t(std::max(0, acc.sparse.values.byteOffset)),
                                           size_t(n), elem, elem, spath + "/values");
      for (int k = 0; k < n; ++k) {
        const size_t target = size_t(read_component(ip + size_t(k) * isize, ictype, false));
        if (target >= acc.count)
          fail(spath + "/indices", "index " + std::to_string(target) + " at element " + std::to_string(k) +
                                       " is out of range (count " + std::to_string(acc.count) + ")");
        for (int c = 0; c < ncomp; ++c)
          out[target * ncomp + c] = read_component(vp + size_t(k) * elem + size_t(c) * csize, acc.componentType, acc.normalized);
      }
    }
    *ncomp_out = ncomp;
    return out;
  }

  std::vector<double> read_scalars(int index, const std::string& use) const {
    int n = 0;
    return read_accessor(index, use, {TINYGLTF_TYPE_SCALAR}, &n);
  }

  // ---- nodes -----------------------------------------------------------

  // A node's morph weights: node.weights, else its mesh's weights, else 0
  // per target. glTF gives every primitive of a mesh the same number of
  // targets, and weights of that length.
  std::vector<double> morph_weights(const tinygltf::Node& src, const std::string& path) const {
    if (src.mesh < 0) {
      if (!src.weights.empty()) fail(path + "/weights", "morph weights on a node without a mesh");
      return {};
    }
    const auto& mesh = model.meshes[size_t(src.mesh)];
    const std::string mpath = idx_path("/meshes", size_t(src.mesh));
    size_t targets = mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size();
    for (size_t k = 1; k < mesh.primitives.size(); ++k)
      if (mesh.primitives[k].targets.size() != targets)
        fail(idx_path(mpath + "/primitives", k) + "/targets", "has " + std::to_string(mesh.primitives[k].targets.size()) +
                                                               " morph targets but primitive 0 has " + std::to_string(targets));
    auto checked = [&](const std::vector<double>& w, const std::string& wpath) {
      if (w.size() != targets)
        fail(wpath, "has " + std::to_string(w.size()) + " weights for " + std::to_string(targets) + " morph targets");
      for (double x : w)
        if (!std::isfinite(x)) fail(wpath, "morph weights must be finite");
      return w;
    };
    if (!src.weights.empty()) return checked(src.weights, path + "/weights");
    if (!mesh.weights.empty()) return checked(mesh.weights, mpath + "/weights");
    return std::vector<double>(targets, 0.0);
  }

  void load_nodes() {
    if (int(model.nodes.size()) > limits.max_nodes) fail("/nodes", "too many nodes");
    scene.nodes.resize(model.nodes.size());
    for (size_t i = 0; i < model.nodes.size(); ++i) {
      const auto& src = model.nodes[i];
      Node& n = scene.nodes[i];
      const std::string path = idx_path("/nodes", i);
      n.name = src.name.empty() ? "node" + std::to_string(i) : src.name;
      if (src.matrix.size() == 16) {
        n.has_matrix = true;
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) n.matrix[c][r] = src.matrix[size_t(c * 4 + r)];  // column-major
      } else if (!src.matrix.empty()) {
        fail(path + "/matrix", "expected 16 numbers");
      }
      if (src.translation.size() == 3) n.translation = vec3(src.translation[0], src.translation[1], src.translation[2]);
      if (src.scale.size() == 3) n.scale = vec3(src.scale[0], src.scale[1], src.scale[2]);
      if (src.rotation.size() == 4)
        n.rotation = quat(src.rotation[3], src.rotation[0], src.rotation[1], src.rotation[2]);  // normalised exactly where used (math/dd.h)
      for (const auto* v : {&src.matrix, &src.translation, &src.rotation, &src.scale})
        for (double x : *v)
          if (!std::isfinite(x)) fail(path, "transform is not finite");
      if (src.mesh >= int(model.meshes.size())) fail(path + "/mesh", "mesh " + std::to_string(src.mesh) + " does not exist");
      n.mesh = src.mesh;
      n.weights = morph_weights(src, path);
      if (src.camera >= int(model.cameras.size()))
        fail(path + "/camera", "camera " + std::to_string(src.camera) + " does not exist (" +
                                   std::to_string(model.cameras.size()) + " cameras)");
      n.camera = src.camera;
      if (src.skin >= 0) scene.ignored.push_back(path + ": skin (mesh drawn in its bind pose)");
      auto ext = src.extensions.find("KHR_lights_punctual");
      if (ext != src.extensions.end() && ext->second.Has("light")) {
        const double lv = ext->second.Get("light").GetNumberAsDouble();
        if (!(lv >= 0 && lv < double(model.lights.size()) && lv == std::floor(lv)))
          fail(path + "/extensions/KHR_lights_punctual/light", "light " + format_number(lv) + " does not exist (" +
                                                                   std::to_string(model.lights.size()) + " lights)");
        const int l = int(lv);
        n.light = l;
      }
      for (size_t k = 0; k < src.children.size(); ++k) {
        const int c = src.children[k];
        const std::string cpath = path + "/children/" + std::to_string(k);
        if (c < 0 || c >= int(model.nodes.size())) fail(cpath, "node " + std::to_string(c) + " does not exist");
        n.children.push_back(c);
      }
    }
    // Parents, and refuse a node with two parents (which includes cycles
    // back to an ancestor, together with the root check below).
    for (size_t i = 0; i < scene.nodes.size(); ++i)
      for (size_t k = 0; k < scene.nodes[i].children.size(); ++k) {
        const int c = scene.nodes[i].children[k];
        if (scene.nodes[c].parent >= 0 || c == int(i))
          fail(idx_path("/nodes", i) + "/children/" + std::to_string(k),
               "node " + std::to_string(c) + " has more than one parent (the hierarchy must be a forest)");
        scene.nodes[c].parent = int(i);
      }
    // Cycle check, linear in the node count: walk up from each node until a
    // root or a node already known to reach one; meeting the current walk
    // again is a cycle.
    {
      std::vector<uint8_t> state(scene.nodes.size(), 0);  // 0 unseen, 1 on this walk, 2 reaches a root
      std::vector<int> walk;
      for (size_t i = 0; i < scene.nodes.size(); ++i) {
        walk.clear();
        int n = int(i);
        while (n >= 0 && state[size_t(n)] == 0) {
          state[size_t(n)] = 1;
          walk.push_back(n);
          n = scene.nodes[size_t(n)].parent;
        }
        if (n >= 0 && state[size_t(n)] == 1) fail(idx_path("/nodes", size_t(n)), "node hierarchy has a cycle");
        for (int w : walk) state[size_t(w)] = 2;
      }
    }
    // The displayed scene.
    if (!model.scenes.empty()) {
      const int s = model.defaultScene >= 0 ? model.defaultScene : 0;
      if (s >= int(model.scenes.size())) fail("/scene", "scene " + std::to_string(s) + " does not exist");
      std::set<int> root_seen;
      for (size_t k = 0; k < model.scenes[s].nodes.size(); ++k) {
        const int r = model.scenes[s].nodes[k];
        if (r < 0 || r >= int(scene.nodes.size()))
          fail(idx_path("/scenes", size_t(s)) + "/nodes/" + std::to_string(k), "node " + std::to_string(r) + " does not exist");
        if (scene.nodes[r].parent >= 0)
          fail(idx_path("/scenes", size_t(s)) + "/nodes/" + std::to_string(k), "a scene root must not have a parent");
        if (root_seen.count(r))
          fail(idx_path("/scenes", size_t(s)) + "/nodes/" + std::to_string(k), "node " + std::to_string(r) + " is listed twice");
        root_seen.insert(r);
        scene.roots.push_back(r);
      }
      if (model.scenes.size() > 1)
        scene.ignored.push_back("/scenes: " + std::to_string(model.scenes.size() - 1) + " scene(s) other than scene " + std::to_string(s));
    } else {
      for (size_t i = 0; i < scene.nodes.size(); ++i)
        if (scene.nodes[i].parent < 0) scene.roots.push_back(int(i));
    }
  }

  // ---- materials and textures --------------------------------------------

  void load_textures() {
    for (size_t i = 0; i < model.textures.size(); ++i) {
      const auto& t = model.textures[i];
      const std::string path = idx_path("/textures", i);
      Texture tex;
      tex.name = t.name;
      if (t.source >= 0) {
        if (t.source >= int(model.images.size())) fail(path + "/source", "image " + std::to_string(t.source) + " does not exist");
        const auto& img = model.images[t.source];
        const std::string ipath = idx_path("/images", size_t(t.source));
        if (img.width > 0 && img.height > 0 && img.component > 0 && !img.image.empty()) {
          const int bytes = img.bits == 16 ? 2 : 1;
          const size_t need = size_t(img.width) * size_t(img.height) * size_t(img.component) * size_t(bytes);
          if (img.image.size() < need) fail(ipath, "decoded image is shorter than its size says");
          tex.width = img.width;
          tex.height = img.height;
          tex.rgba.resize(size_t(img.width) * size_t(img.height) * 4);
          for (size_t p = 0; p < size_t(img.width) * size_t(img.height); ++p) {
            uint8_t c[4] = {0, 0, 0, 255};
            for (int k = 0; k < img.component && k < 4; ++k)
              c[k] = img.image[(p * size_t(img.component) + size_t(k)) * size_t(bytes) + size_t(bytes - 1)];
            if (img.component < 3) c[1] = c[2] = c[0];  // grey (+alpha)
            if (img.component == 2) { c[3] = img.image[(p * 2 + 1) * size_t(bytes) + size_t(bytes - 1)]; }
            std::memcpy(&tex.rgba[p * 4], c, 4);
          }
        } else {
          scene.ignored.push_back(ipath + ": image could not be decoded (texture treated as white)");
        }
      }
      if (t.sampler >= 0) {
        if (t.sampler >= int(model.samplers.size())) fail(path + "/sampler", "sampler does not exist");
        const auto& s = model.samplers[t.sampler];
        tex.repeat_s = s.wrapS != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
        tex.repeat_t = s.wrapT != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
        tex.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
        if (s.wrapS == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT || s.wrapT == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT)
          scene.ignored.push_back(idx_path("/samplers", size_t(t.sampler)) + ": MIRRORED_REPEAT (treated as REPEAT)");
      }
      scene.textures.push_back(std::move(tex));
    }
  }

  void load_materials() {
    for (size_t i = 0; i < model.materials.size(); ++i) {
      const auto& m = model.materials[i];
      const std::string path = idx_path("/materials", i);
      Material mat;
      mat.name = m.name;
      mat.double_sided = m.doubleSided;
      const auto& f = m.pbrMetallicRoughness.baseColorFactor;
      if (f.size() == 4) mat.base_color = vec4(f[0], f[1], f[2], f[3]);
      const auto& ti = m.pbrMetallicRoughness.baseColorTexture;
      if (ti.index >= 0) {
        if (ti.index >= int(scene.textures.size()))
          fail(path + "/pbrMetallicRoughness/baseColorTexture/index", "texture " + std::to_string(ti.index) + " does not exist");
        mat.base_color_texture = ti.index;
        mat.texcoord = ti.texCoord;
        auto ext = ti.extensions.find("KHR_texture_transform");
        if (ext != ti.extensions.end()) {
          const auto& v = ext->second;
          auto num2 = [&](const char* key, vec2 def) {
            if (!v.Has(key)) return def;
            const auto& a = v.Get(key);
            if (!a.IsArray() || a.ArrayLen() != 2)
              fail(path + "/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform/" + key, "expected 2 numbers");
            return vec2(a.Get(0).GetNumberAsDouble(), a.Get(1).GetNumberAsDouble());
          };
          mat.uv_transform.offset = num2("offset", vec2(0.0));
          mat.uv_transform.scale = num2("scale", vec2(1.0));
          if (v.Has("rotation")) mat.uv_transform.rotation = v.Get("rotation").GetNumberAsDouble();
          if (v.Has("texCoord")) mat.texcoord = v.Get("texCoord").GetNumberAsInt();
          const TextureTransform& t = mat.uv_transform;
          for (double x : {t.offset.x, t.offset.y, t.scale.x, t.scale.y, t.rotation})
            if (!std::isfinite(x))
              fail(path + "/pbrMetallicRoughness/baseColorTexture/extensions/KHR_texture_transform", "expected finite numbers");
        }
      }
      if (m.alphaMode == "BLEND" || m.alphaMode == "MASK")
        scene.ignored.push_back(path + ": alphaMode " + m.alphaMode + " (drawn opaque)");
      scene.materials.push_back(mat);
    }
  }

  // ---- meshes and particles ---------------------------------------------

  std::map<std::pair<int, int>, int> mesh_cache;  // (gltf mesh, primitive) -> Scene::meshes index

  int load_triangles(int mi, int pi) {
    auto it = mesh_cache.find({mi, pi});
    if (it != mesh_cache.end()) return it->second;
    const auto& prim = model.meshes[mi].primitives[pi];
    const std::string path = idx_path(idx_path("/meshes", size_t(mi)) + "/primitives", size_t(pi));
    Mesh mesh;
    mesh.name = model.meshes[mi].name;
    mesh.gltf_mesh = mi;
    mesh.gltf_primitive = pi;
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) fail(path + "/attributes", "expected a POSITION attribute");
    int n = 0;
    std::vector<double> p = read_accessor(pos->second, path + "/attributes/POSITION", {TINYGLTF_TYPE_VEC3}, &n);
    const size_t nv = p.size() / 3;
    mesh.positions.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      for (int c = 0; c < 3; ++c)
        if (!(std::abs(p[3 * v + size_t(c)]) <= kMaxVertexCoordinate))
          fail(path + "/attributes/POSITION", "vertex " + std::to_string(v) + " is not finite or lies beyond +-1e15 (" +
                                                  format_number(p[3 * v + size_t(c)]) + ")");
      mesh.positions[v] = vec3f(float(p[3 * v]), float(p[3 * v + 1]), float(p[3 * v + 2]));
    }
    auto nrm = prim.attributes.find("NORMAL");
    if (nrm != prim.attributes.end()) {
      std::vector<double> q = read_accessor(nrm->second, path + "/attributes/NORMAL", {TINYGLTF_TYPE_VEC3}, &n);
      if (q.size() != p.size()) fail(path + "/attributes/NORMAL", "count differs from POSITION's");
      mesh.normals.resize(nv);
      for (size_t v = 0; v < nv; ++v) {
        for (int c = 0; c < 3; ++c)
          if (!std::isfinite(q[3 * v + size_t(c)])) fail(path + "/attributes/NORMAL", "normal " + std::to_string(v) + " is not finite");
        mesh.normals[v] = vec3f(float(q[3 * v]), float(q[3 * v + 1]), float(q[3 * v + 2]));
      }
    }
    for (int set = 0; set < 2; ++set) {
      auto tc = prim.attributes.find("TEXCOORD_" + std::to_string(set));
      if (tc == prim.attributes.end()) continue;
      std::vector<double> q = read_accessor(tc->second, path + "/attributes/TEXCOORD_" + std::to_string(set), {TINYGLTF_TYPE_VEC2}, &n);
      if (q.size() / 2 != nv) fail(path + "/attributes/TEXCOORD_" + std::to_string(set), "count differs from POSITION's");
      auto& dst = set == 0 ? mesh.texcoords0 : mesh.texcoords1;
      dst.resize(nv);
      for (size_t v = 0; v < nv; ++v) {
        // Finite in float: texel lookups take any finite coordinate.
        if (!(std::abs(q[2 * v]) <= 3e38 && std::abs(q[2 * v + 1]) <= 3e38))
          fail(path + "/attributes/TEXCOORD_" + std::to_string(set), "texture coordinate " + std::to_string(v) + " is not finite");
        dst[v] = vec2f(float(q[2 * v]), float(q[2 * v + 1]));
      }
    }
    // Vertex order of the draw.
    std::vector<uint32_t> order;
    if (prim.indices >= 0) {
      std::vector<double> idx = read_scalars(prim.indices, path + "/indices");
      const auto& acc = model.accessors[prim.indices];
      if (acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(idx_path("/accessors", size_t(prim.indices)) + "/componentType", "indices must be unsigned integers");
      order.resize(idx.size());
      for (size_t k = 0; k < idx.size(); ++k) {
        if (idx[k] >= double(nv))
          fail(idx_path("/accessors", size_t(prim.indices)),
               "index " + std::to_string(uint64_t(idx[k])) + " at element " + std::to_string(k) +
                   " is out of range (POSITION has " + std::to_string(nv) + " vertices)");
        order[k] = uint32_t(idx[k]);
      }
    } else {
      order.resize(nv);
      for (size_t k = 0; k < nv; ++k) order[k] = uint32_t(k);
    }
    switch (prim.mode) {
      case TINYGLTF_MODE_TRIANGLES:
        if (order.size() % 3 != 0)
          scene.ignored.push_back(path + ": " + std::to_string(order.size() % 3) + " trailing vertices of an incomplete triangle");
        mesh.indices.assign(order.begin(), order.begin() + ptrdiff_t(order.size() / 3 * 3));
        break;
      case TINYGLTF_MODE_TRIANGLE_STRIP:
        for (size_t k = 2; k < order.size(); ++k) {
          // Every other triangle is flipped to keep a consistent winding.
          if (k % 2 == 0) mesh.indices.insert(mesh.indices.end(), {order[k - 2], order[k - 1], order[k]});
          else mesh.indices.insert(mesh.indices.end(), {order[k - 1], order[k - 2], order[k]});
        }
        break;
      case TINYGLTF_MODE_TRIANGLE_FAN:
        for (size_t k = 2; k < order.size(); ++k) mesh.indices.insert(mesh.indices.end(), {order[0], order[k - 1], order[k]});
        break;
    }
    if (prim.material >= int(scene.materials.size())) fail(path + "/material", "material " + std::to_string(prim.material) + " does not exist");
    mesh.material = prim.material;
    if (!prim.targets.empty()) scene.ignored.push_back(path + ": morph targets");
    scene.meshes.push_back(std::move(mesh));
    const int id = int(scene.meshes.size()) - 1;
    mesh_cache[{mi, pi}] = id;
    return id;
  }

  // A POINTS primitive in the extension's form: it has the extension, or
  // an attribute named under it.
  static bool uses_particle_extension(const tinygltf::Primitive& prim) {
    if (prim.extensions.count("SBV_particles")) return true;
    for (const auto& a : prim.attributes)
      if (a.first.rfind("_SBV_", 0) == 0) return true;
    return false;
  }

  void load_particles(int node, int mi, int pi, const ParticleSchema& sc) {
    const auto& prim = model.meshes[mi].primitives[pi];
    const std::string path = idx_path(idx_path("/meshes", size_t(mi)) + "/primitives", size_t(pi));
    ParticleSystem ps;
    ps.name = model.meshes[mi].name.empty() ? "mesh" + std::to_string(mi) : model.meshes[mi].name;
    ps.node = node;
    ps.gltf_mesh = mi;
    ps.gltf_primitive = pi;
    ps.attribute_prefix = sc.extension ? "_SBV_" : "_";
    // Kind and phase parameter from the schema's parameters object.
    const bool extension = sc.extension;
    const std::string params = path + sc.params;
    // (tinygltf drops an extension whose value is not an object.)
    if (extension && !prim.extensions.count("SBV_particles"))
      fail(params, "expected an object {\"kind\", \"g\", \"detail\"} (the primitive has _SBV_ attributes)");
    const tinygltf::Value& ex = extension ? prim.extensions.at("SBV_particles") : prim.extras;
    if (!ex.IsObject() || !ex.Has("kind") || !ex.Get("kind").IsString())
      fail(params + "/kind", "expected the particle kind: \"smoke\", \"dust\" or \"fire\"");
    const std::string kind = ex.Get("kind").Get<std::string>();
    if (kind == "smoke") ps.kind = ParticleKind::smoke;
    else if (kind == "dust") ps.kind = ParticleKind::dust;
    else if (kind == "fire") ps.kind = ParticleKind::fire;
    else fail(params + "/kind", "unknown particle kind \"" + kind + "\"; expected \"smoke\", \"dust\" or \"fire\"");
    if (ex.Has("g")) {
      if (!ex.Get("g").IsNumber()) fail(params + "/g", "expected a number in (-1, 1)");
      ps.g = ex.Get("g").GetNumberAsDouble();
      if (!(ps.g > -1.0 && ps.g < 1.0)) fail(params + "/g", "phase parameter g must lie in (-1, 1)");
    }
    auto attr = [&](const std::string& name, bool required) -> int {
      auto it = prim.attributes.find(name);
      if (it == prim.attributes.end()) {
        if (required) fail(path + "/attributes", "particles need a " + name + " attribute");
        return -1;
      }
      return it->second;
    };
    int n = 0;
    const std::string apos = path + "/attributes/POSITION";
    std::vector<double> p = read_accessor(attr("POSITION", true), apos, {TINYGLTF_TYPE_VEC3}, &n);
    const size_t count = p.size() / 3;
    auto scalar_attr = [&](const std::string& name, bool required, auto&& valid, const char* expected) {
      std::vector<double> v;
      const int a = attr(name, required);
      if (a < 0) return v;
      const std::string apath = path + "/attributes/" + name;
      v = read_scalars(a, apath);
      if (v.size() != count)
        fail(apath, "has " + std::to_string(v.size()) + " values but POSITION has " + std::to_string(count));
      for (size_t i = 0; i < count; ++i)
        if (!valid(v[i]))
          fail(apath, "particle " + std::to_string(i) + " has " + name + " = " + std::to_string(v[i]) + ", expected " + expected);
      return v;
    };
    ps.positions.resize(count);
    for (size_t i = 0; i < count; ++i) {
      ps.positions[i] = vec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      if (!std::isfinite(p[3 * i]) || !std::isfinite(p[3 * i + 1]) || !std::isfinite(p[3 * i + 2]))
        fail(apos, "particle " + std::to_string(i) + " has a non-finite position");
    }
    ps.radius = scalar_attr(sc.radius, true, [](double r) { return std::isfinite(r) && r > 0; }, "a finite radius > 0");
    ps.density = scalar_attr(sc.density, true, [](double t) { return std::isfinite(t) && t >= 0; }, "a finite density >= 0");
    ps.albedo = scalar_attr(sc.albedo, false, [](double a) { return a >= 0 && a <= 1; }, "an albedo in [0, 1]");
    ps.temperature = scalar_attr(sc.temperature, false, [](double t) { return std::isfinite(t) && t > 0; }, "a temperature > 0 K");
    if (ps.albedo.empty()) {
      // Defaults from the article: smoke a = 0.2, dust a = 0.95; fire is a
      // pure emitter (a = 0).
      const double a = ps.kind == ParticleKind::smoke ? 0.2 : ps.kind == ParticleKind::dust ? 0.95 : 0.0;
      ps.albedo.assign(count, a);
    }
    if (ps.kind == ParticleKind::fire && ps.temperature.empty())
      fail(path + "/attributes", std::string("fire particles need a ") + sc.temperature + " attribute (kelvin)");
    if (ex.Has("detail")) load_detail(ex.Get("detail"), params + "/detail", path, sc, count, attr(sc.detail, true), ps);
    else if (attr(sc.detail, false) >= 0)
      fail(path + "/attributes/" + sc.detail, std::string("a ") + sc.detail + " attribute needs " + sc.label + ".detail (the texture)");
    for (size_t k = 0; k < prim.targets.size(); ++k) ps.targets.push_back(load_particle_target(prim, ps, k, path, sc));
    scene.particles.push_back(std::move(ps));
  }

  // Morph target k of a particle primitive: deltas of POSITION and the
  // schema's radius, density, albedo and temperature, each optional, each
  // one per particle (docs/scenes.md, "Particle schema"). A delta of an attribute the
  // primitive does not have would morph a default; temperature needs the
  // attribute.
  ParticleMorphTarget load_particle_target(const tinygltf::Primitive& prim, const ParticleSystem& ps, size_t k, const std::string& path,
                                           const ParticleSchema& sc) {
    const std::string tpath = idx_path(path + "/targets", k);
    const size_t count = ps.positions.size();
    ParticleMorphTarget t;
    for (const auto& entry : prim.targets[k]) {
      const std::string& name = entry.first;
      const int accessor = entry.second;  // a plain variable: C++17 lambdas cannot capture a structured binding
      const std::string apath = tpath + "/" + name;
      auto deltas = [&](int components) {
        int n = 0;
        std::vector<double> v = read_accessor(accessor, apath, {components == 3 ? TINYGLTF_TYPE_VEC3 : TINYGLTF_TYPE_SCALAR}, &n);
        if (v.size() != size_t(components) * count)
          fail(apath, "has " + std::to_string(v.size() / size_t(components)) + " values but POSITION has " + std::to_string(count));
        for (size_t i = 0; i < v.size(); ++i)
          if (!(std::abs(v[i]) <= 1e30)) fail(apath, "particle " + std::to_string(i / size_t(components)) + " has a non-finite delta");
        return v;
      };
      if (name == "POSITION") {
        const std::vector<double> v = deltas(3);
        t.position.resize(count);
        for (size_t i = 0; i < count; ++i) t.position[i] = vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
      } else if (name == sc.radius) t.radius = deltas(1);
      else if (name == sc.density) t.density = deltas(1);
      else if (name == sc.albedo) t.albedo = deltas(1);
      else if (name == sc.temperature) {
        if (ps.temperature.empty())
          fail(apath, std::string("a ") + sc.temperature + " delta needs the primitive's " + sc.temperature + " attribute");
        t.temperature = deltas(1);
      } else
        scene.ignored.push_back(apath + ": morph target attribute (particles morph POSITION, " + sc.radius + ", " + sc.density + ", " +
                                sc.albedo + ", " + sc.temperature + ")");
    }
    return t;
  }

  // extras.detail of a particle primitive: {"image", "frames", "fps",
  // "scale", "amplitude", "T1"}, and the per-particle _DETAIL (VEC3: u, v
  // offset in tiles, start time in seconds).
  void load_detail(const tinygltf::Value& d, const std::string& dpath, const std::string& path, const ParticleSchema& sc, size_t count,
                   int detail_attr, ParticleSystem& ps) {
    if (!d.IsObject()) fail(dpath, "expected an object {\"image\", \"frames\", \"fps\", ...}");
    auto number = [&](const char* key, bool required, double fallback, auto&& valid, const char* expected) {
      if (!d.Has(key)) {
        if (required) fail(dpath + "/" + key, std::string("missing; expected ") + expected);
        return fallback;
      }
      if (!d.Get(key).IsNumber()) fail(dpath + "/" + key, std::string("expected ") + expected);
      const double v = d.Get(key).GetNumberAsDouble();
      if (!valid(v)) fail(dpath + "/" + key, std::string("expected ") + expected + ", got " + std::to_string(v));
      return v;
    };
    auto whole = [](double v) { return std::isfinite(v) && v == std::floor(v); };
    const double image = number("image", true, 0, [&](double v) { return whole(v) && v >= 0 && v < double(model.images.size()); },
                                "the index of an image of this file");
    const double frames = number("frames", true, 0, [&](double v) { return whole(v) && v >= 1 && v <= 4096; }, "a frame count in [1, 4096]");
    const double fps = number("fps", false, 0.0, [](double v) { return std::isfinite(v) && v >= 0 && v <= 1e4; }, "frames per second in [0, 10000]");
    ps.detail.scale = number("scale", false, 0.25, [](double v) { return std::isfinite(v) && v > 0 && v <= 1e3; }, "a scale in (0, 1000] tiles");
    ps.detail.amplitude = number("amplitude", false, 0.5, [](double v) { return v >= 0 && v <= 1; }, "an amplitude in [0, 1]");
    ps.detail.t1 = number("T1", false, 0.0, [](double v) { return std::isfinite(v) && std::abs(v) <= 1e5; }, "a temperature scale in K, |T1| <= 1e5");
    if (ps.detail.t1 != 0.0 && ps.kind != ParticleKind::fire) fail(dpath + "/T1", "only fire particles have a temperature to perturb");
    const int img = int(image), nf = int(frames);
    // One texture per (image, frames, fps), shared by the systems that read it.
    for (size_t k = 0; k < scene.details.size(); ++k)
      if (scene.details[k].image == img && scene.details[k].frames == nf && scene.details[k].fps == fps) ps.detail.texture = int(k);
    if (ps.detail.texture < 0) {
      const auto& im = model.images[size_t(img)];
      const std::string ipath = idx_path("/images", size_t(img));
      if (!(im.width > 0 && im.height > 0 && im.component > 0) || im.image.empty()) fail(ipath, "the detail image could not be decoded");
      if (im.width % nf != 0) fail(ipath, "a detail atlas of " + std::to_string(nf) + " frames needs a width divisible by it; got " + std::to_string(im.width));
      const int bytes = im.bits == 16 ? 2 : 1;
      const size_t px = size_t(im.width) * size_t(im.height);
      if (im.image.size() < px * size_t(im.component) * size_t(bytes)) fail(ipath, "decoded image is shorter than its size says");
      DetailTexture t;
      t.image = img;
      t.width = im.width / nf;
      t.height = im.height;
      t.frames = nf;
      t.fps = fps;
      t.texels.resize(px);
      // The first channel (grey, or red), most significant byte.
      for (size_t i = 0; i < px; ++i) t.texels[i] = float(im.image[(i * size_t(im.component)) * size_t(bytes) + size_t(bytes - 1)]) / 255.0f;
      scene.details.push_back(std::move(t));
      ps.detail.texture = int(scene.details.size()) - 1;
    }
    const std::string apath = path + "/attributes/" + sc.detail;
    int n = 0;
    const std::vector<double> v = read_accessor(detail_attr, apath, {TINYGLTF_TYPE_VEC3}, &n);
    if (v.size() != 3 * count) fail(apath, "has " + std::to_string(v.size() / 3) + " values but POSITION has " + std::to_string(count));
    ps.detail_at.resize(count);
    for (size_t i = 0; i < count; ++i) {
      ps.detail_at[i] = vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
      if (!(std::abs(v[3 * i]) <= 1e6) || !(std::abs(v[3 * i + 1]) <= 1e6) || !(std::abs(v[3 * i + 2]) <= 1e6))
        fail(apath, "particle " + std::to_string(i) + " has an offset beyond 1e6 tiles or a start time beyond 1e6 s (or not a number)");
    }
  }

  void load_meshes() {
    // Walk the displayed scene's nodes.
    std::vector<int> stack(scene.roots.rbegin(), scene.roots.rend());
    std::vector<char> reached(scene.nodes.size(), 0);
    while (!stack.empty()) {
      const int node = stack.back();
      stack.pop_back();
      reached[node] = 1;
      const Node& nd = scene.nodes[node];
      for (auto it = nd.children.rbegin(); it != nd.children.rend(); ++it) stack.push_back(*it);
      if (nd.mesh < 0) continue;
      const auto& mesh = model.meshes[nd.mesh];
      for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const auto& prim = mesh.primitives[pi];
        const std::string path = idx_path(idx_path("/meshes", size_t(nd.mesh)) + "/primitives", pi);
        switch (prim.mode) {
          case TINYGLTF_MODE_TRIANGLES:
          case TINYGLTF_MODE_TRIANGLE_STRIP:
          case TINYGLTF_MODE_TRIANGLE_FAN:
            scene.instances.push_back({load_triangles(nd.mesh, int(pi)), node});
            break;
          case TINYGLTF_MODE_POINTS:
            if (uses_particle_extension(prim)) load_particles(node, nd.mesh, int(pi), kExtensionSchema);
            else if (prim.attributes.count("_RADIUS")) {
              load_particles(node, nd.mesh, int(pi), kExtrasSchema);
              const std::string w = path + ": particles in extras with _RADIUS, _DENSITY, ... (deprecated; write the SBV_particles extension)";
              if (std::find(scene.warnings.begin(), scene.warnings.end(), w) == scene.warnings.end()) scene.warnings.push_back(w);
            } else scene.ignored.push_back(path + ": POINTS without SBV_particles or _RADIUS (not particles; points are not drawn)");
            break;
          case TINYGLTF_MODE_LINE:
          case TINYGLTF_MODE_LINE_LOOP:
          case TINYGLTF_MODE_LINE_STRIP:
            scene.ignored.push_back(path + ": LINES primitive (sbv draws triangles and particles only)");
            break;
          default:
            fail(path + "/mode", "unknown primitive mode " + std::to_string(prim.mode));
        }
      }
    }
    size_t unreached = 0;
    for (char r : reached) unreached += r ? 0 : 1;
    if (unreached) scene.ignored.push_back("/nodes: " + std::to_string(unreached) + " node(s) not in the displayed scene");
  }

  // ---- cameras, lights, animations ------------------------------------------

  void load_cameras() {
    for (size_t i = 0; i < model.cameras.size(); ++i) {
      const auto& c = model.cameras[i];
      const std::string path = idx_path("/cameras", i);
      Camera cam;
      cam.name = c.name.empty() ? "camera" + std::to_string(i) : c.name;
      if (c.type == "perspective") {
        const auto& p = c.perspective;
        if (!(p.yfov > 0 && p.yfov < pi)) fail(path + "/perspective/yfov", "expected 0 < yfov < pi radians");
        if (!(p.znear > 0) || !std::isfinite(p.znear)) fail(path + "/perspective/znear", "expected znear > 0");
        if (p.zfar != 0 && !(p.zfar > p.znear)) fail(path + "/perspective/zfar", "expected zfar > znear");
        if (p.aspectRatio < 0) fail(path + "/perspective/aspectRatio", "expected aspectRatio > 0");
        cam.yfov = p.yfov;
        cam.aspect = p.aspectRatio;
        cam.znear = p.znear;
        cam.zfar = p.zfar > 0 ? p.zfar : inf;
      } else if (c.type == "orthographic") {
        cam.type = CameraType::orthographic;
        cam.znear = c.orthographic.znear;
        cam.zfar = c.orthographic.zfar;
      } else {
        fail(path + "/type", "unknown camera type \"" + c.type + "\"");
      }
      scene.cameras.push_back(cam);
    }
    // Each camera is placed by the first node that refers to it.
    for (size_t i = 0; i < scene.nodes.size(); ++i) {
      const int c = scene.nodes[i].camera;
      if (c >= 0 && scene.cameras[c].node < 0) scene.cameras[c].node = int(i);
    }
    for (size_t i = 0; i < scene.cameras.size(); ++i)
      if (scene.cameras[i].node < 0) scene.ignored.push_back(idx_path("/cameras", i) + ": no node places this camera");
    scene.cameras.erase(std::remove_if(scene.cameras.begin(), scene.cameras.end(), [](const Camera& c) { return c.node < 0; }),
                        scene.cameras.end());
    for (auto& n : scene.nodes) n.camera = -1;
    for (size_t i = 0; i < scene.cameras.size(); ++i) scene.nodes[scene.cameras[i].node].camera = int(i);
  }

  void load_lights() {
    for (size_t i = 0; i < model.lights.size(); ++i) {
      const auto& l = model.lights[i];
      const std::string path = "/extensions/KHR_lights_punctual/lights/" + std::to_string(i);
      Light light;
      light.name = l.name.empty() ? "light" + std::to_string(i) : l.name;
      if (l.type == "directional") light.type = LightType::directional;
      else if (l.type == "point") light.type = LightType::point;
      else if (l.type == "spot") light.type = LightType::spot;
      else fail(path + "/type", "unknown light type \"" + l.type + "\"");
      if (l.color.size() == 3) light.color = vec3(l.color[0], l.color[1], l.color[2]);
      light.intensity = l.intensity;
      if (!(light.intensity >= 0) || !std::isfinite(light.intensity)) fail(path + "/intensity", "expected a finite intensity >= 0");
      light.range = l.range > 0 ? l.range : inf;
      scene.lights.push_back(light);
    }
    for (size_t i = 0; i < scene.nodes.size(); ++i)
      if (scene.nodes[i].light >= 0 && scene.lights[scene.nodes[i].light].node < 0) scene.lights[scene.nodes[i].light].node = int(i);
  }

  void load_animations() {
    for (size_t a = 0; a < model.animations.size(); ++a) {
      const auto& src = model.animations[a];
      const std::string path = idx_path("/animations", a);
      Animation anim;
      anim.name = src.name.empty() ? "animation" + std::to_string(a) : src.name;
      anim.start = inf;
      anim.end = -inf;
      for (size_t c = 0; c < src.channels.size(); ++c) {
        const auto& ch = src.channels[c];
        const std::string cpath = idx_path(path + "/channels", c);
        AnimChannel out;
        if (ch.target_path == "translation") out.path = AnimPath::translation;
        else if (ch.target_path == "rotation") out.path = AnimPath::rotation, out.width = 4;
        else if (ch.target_path == "scale") out.path = AnimPath::scale;
        else if (ch.target_path == "weights") out.path = AnimPath::weights;
        else fail(cpath + "/target/path", "unknown animation path \"" + ch.target_path + "\"");
        if (ch.target_node < 0 || ch.target_node >= int(scene.nodes.size()))
          fail(cpath + "/target/node", "node " + std::to_string(ch.target_node) + " does not exist");
        const Node& target = scene.nodes[size_t(ch.target_node)];
        if (out.path == AnimPath::weights) {
          if (target.weights.empty()) fail(cpath + "/target/node", "morph weights animated on a node whose mesh has no morph targets");
          out.width = int(target.weights.size());
        } else if (target.has_matrix) {
          fail(cpath + "/target/node", "animated node has a matrix (glTF requires TRS for animation targets)");
        }
        out.node = ch.target_node;
        if (ch.sampler < 0 || ch.sampler >= int(src.samplers.size()))
          fail(cpath + "/sampler", "sampler " + std::to_string(ch.sampler) + " does not exist");
        const auto& smp = src.samplers[ch.sampler];
        const std::string spath = idx_path(path + "/samplers", size_t(ch.sampler));
        if (smp.interpolation == "LINEAR") out.interp = AnimInterp::linear;
        else if (smp.interpolation == "STEP") out.interp = AnimInterp::step;
        else if (smp.interpolation == "CUBICSPLINE") out.interp = AnimInterp::cubic_spline;
        else fail(spath + "/interpolation", "unknown interpolation \"" + smp.interpolation + "\"");
        out.times = read_scalars(smp.input, spath + "/input");
        for (size_t k = 0; k < out.times.size(); ++k) {
          if (!std::isfinite(out.times[k]) || (k > 0 && !(out.times[k] > out.times[k - 1])))
            fail(idx_path("/accessors", size_t(smp.input)), "key times must be finite and strictly increasing (key " + std::to_string(k) + ")");
        }
        int n = 0;
        const int type = out.path == AnimPath::rotation ? TINYGLTF_TYPE_VEC4
                         : out.path == AnimPath::weights ? TINYGLTF_TYPE_SCALAR
                                                         : TINYGLTF_TYPE_VEC3;
        out.values = read_accessor(smp.output, spath + "/output", {type}, &n);
        const size_t per_key = size_t(out.width) * (out.interp == AnimInterp::cubic_spline ? 3 : 1);
        if (out.values.size() != per_key * out.times.size())
          fail(idx_path("/accessors", size_t(smp.output)) + "/count",
               "expected " + std::to_string(per_key / size_t(n) * out.times.size()) + " output values for " +
                   std::to_string(out.times.size()) + " keys" +
                   (out.path == AnimPath::weights ? " of " + std::to_string(out.width) + " morph weights" : std::string()));
        for (double v : out.values)
          if (!std::isfinite(v)) fail(idx_path("/accessors", size_t(smp.output)), "animation values must be finite");
        anim.start = std::min(anim.start, out.times.front());
        anim.end = std::max(anim.end, out.times.back());
        anim.channels.push_back(std::move(out));
      }
      if (anim.channels.empty()) { anim.start = anim.end = 0.0; }
      scene.animations.push_back(std::move(anim));
    }
  }

  // Required extensions were checked before parsing (preflight); the
  // others used are listed as ignored.
  void check_extensions() {
    for (const auto& e : model.extensionsUsed)
      if (!extension_supported(e)) scene.ignored.push_back("/extensionsUsed: " + e + " (not supported, ignored)");
  }
};

// tinygltf reads the files a scene refers to through these: only regular
// files, inside the scene's folder unless allowed, bounded in size.
struct FsContext {
  std::string dir;
  bool allow_outside = false;
  uint64_t max_bytes = 0;
};
bool fs_exists(const std::string& abs, void* user) {
  const auto* c = static_cast<const FsContext*>(user);
  std::error_code ec;
  return (c->allow_outside || inside_folder(abs, c->dir)) && std::filesystem::is_regular_file(abs, ec);
}
std::string fs_expand(const std::string& p, void*) { return p; }  // no ~ or $VAR expansion
// tinygltf's error text as sbv's: its "image[N]" or "buffer[N]" as the
// JSON pointer /images/N or /buffers/N, each line cut to 160 characters
// (a message may quote a whole data: URI), the decoder's word for what
// was wrong kept.
Error parser_error(const std::string& path, std::string err) {
  while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
  std::string pointer;
  for (const auto& [word, list] : {std::pair<const char*, const char*>{"image[", "/images/"}, {"buffer[", "/buffers/"}}) {
    const size_t at = err.find(word);
    if (at == std::string::npos || !pointer.empty()) continue;
    const size_t num = at + std::strlen(word), close = err.find(']', num);
    if (close != std::string::npos && close > num && err.find_first_not_of("0123456789", num) == close)
      pointer = list + err.substr(num, close - num);
  }
  std::string shown;
  for (size_t a = 0, b; a < err.size(); a = b + 1) {
    b = err.find('\n', a);
    if (b == std::string::npos) b = err.size();
    std::string line = err.substr(a, b - a);
    if (line.size() > 160) line = line.substr(0, 157) + "...";
    if (!line.empty()) shown += (shown.empty() ? "" : "; ") + line;
  }
  if (shown.empty()) shown = "parse failed";
  return Error({path, pointer}, "not a readable glTF 2.0 file: " + shown);
}

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& abs, void* user) {
  const auto* c = static_cast<const FsContext*>(user);
  std::string why;
  if (read_scene_resource(abs, c->dir, c->allow_outside, c->max_bytes, out, &why)) return true;
  if (err) *err += "cannot read '" + abs + "': " + why + "\n";
  return false;
}
bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "sbv's loader writes no files\n";
  return false;
}

}  // namespace

Scene load_gltf(const std::string& path, const LoadLimits& limits) {
  return load_gltf_memory(read_scene_file(path, limits), limits);
}

Scene load_gltf_memory(const std::string& name, const std::string& dir, const std::vector<unsigned char>& bytes,
                       const LoadLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) throw Error({name, ""}, "larger than sbv's limit of " + std::to_string(limits.max_file_bytes) + " bytes");
  return load_gltf_memory(scene_file_from_bytes(name, dir, bytes), limits);
}

Scene load_gltf_memory(const SceneFile& file, const LoadLimits& limits) {
  const std::string& path = file.path;
  // Stage 1: every range, count and URI in the JSON, before tinygltf
  // (which trusts them) parses anything.
  preflight(file, limits);
  // Stage 2: tinygltf, reading referred files only through sbv's checks.
  FsContext ctx{file.dir, limits.allow_outside_uris, limits.max_file_bytes};
  tinygltf::TinyGLTF gltf;
  gltf.SetFsCallbacks(tinygltf::FsCallbacks{fs_exists, fs_expand, fs_read, fs_write, &ctx});
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = file.glb ? gltf.LoadBinaryFromMemory(&model, &err, &warn, file.bytes.data(), unsigned(file.bytes.size()), file.dir)
                           : gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(file.bytes.data()),
                                                      unsigned(file.bytes.size()), file.dir);
  if (!ok) throw parser_error(path, err);
  if (model.asset.version.rfind("2.", 0) != 0)
    throw Error({path, "/asset/version"}, "expected glTF version 2.x, got \"" + model.asset.version + "\"");
  Scene scene;
  scene.path = path;
  Loader ld{path, limits, model, scene, {}};
  ld.check_extensions();
  ld.load_nodes();
  ld.load_textures();
  ld.load_materials();
  ld.load_lights();
  ld.load_cameras();
  ld.load_meshes();
  ld.load_animations();
  // The parser's warnings are part of what was left out.
  for (size_t a = 0, b; a < warn.size(); a = b + 1) {
    b = warn.find('\n', a);
    if (b == std::string::npos) b = warn.size();
    if (b > a) scene.ignored.push_back("glTF parser: " + warn.substr(a, b - a));
  }
  if (scene.cameras.empty()) add_default_camera(scene);
  return scene;
}

}  // namespace sbv
