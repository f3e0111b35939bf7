// The certified reference (docs/design.md): double-double arithmetic and
// eye-relative placement against Boost.Multiprecision at 50 digits, at
// every magnitude glTF can hold, each with a negative control that must
// fail; mirrored cameras; the far plane.
#include "gltf_builder.h"
#include "math/dd.h"
#include "scene/animation.h"
#include "scene/camera.h"
#include "scene/gltf_load.h"
#include "test_util.h"
#include "trace/reference.h"

#include <boost/multiprecision/cpp_bin_float.hpp>
#include <gtest/gtest.h>

#include <random>

namespace sbv {
namespace {

using big = boost::multiprecision::cpp_bin_float_50;
big exact(const dd& a) { return big(a.hi) + big(a.lo); }
double rel_err(const big& got, const big& want) { return want == 0 ? double(abs(got)) : double(abs((got - want) / want)); }

// Random doubles over 60 binades, both signs.
double random_double(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> m(1.0, 2.0), e(-30.0, 30.0);
  return (rng() & 1 ? -1.0 : 1.0) * m(rng) * std::exp2(std::round(e(rng)));
}

TEST(DoubleDouble, ErrorFreeTransformationsAreExact) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20000; ++i) {
    const double a = random_double(rng), b = random_double(rng);
    const dd s = two_sum(a, b), p = two_prod(a, b);
    ASSERT_EQ(exact(s), big(a) + big(b)) << a << " + " << b;
    ASSERT_EQ(exact(p), big(a) * big(b)) << a << " * " << b;
  }
}

TEST(DoubleDouble, ArithmeticHolds104Bits) {
  std::mt19937_64 rng(11);
  double worst_add = 0, worst_mul = 0, worst_div = 0, worst_plain = 0;
  for (int i = 0; i < 20000; ++i) {
    const dd a = two_sum(random_double(rng), random_double(rng) * 1e-17);
    const dd b = two_sum(random_double(rng), random_double(rng) * 1e-17);
    worst_add = std::max(worst_add, rel_err(exact(a + b), exact(a) + exact(b)));
    worst_mul = std::max(worst_mul, rel_err(exact(a * b), exact(a) * exact(b)));
    worst_div = std::max(worst_div, rel_err(exact(a / b), exact(a) / exact(b)));
    worst_plain = std::max(worst_plain, rel_err(big(a.hi * b.hi), exact(a) * exact(b)));  // negative control
  }
  EXPECT_LT(worst_add, 0x1p-100);
  EXPECT_LT(worst_mul, 0x1p-100);
  EXPECT_LT(worst_div, 0x1p-100);
  EXPECT_GT(worst_plain, 0x1p-60);  // plain double is nowhere near: the check can fail
}

// ---- placement at every magnitude ----------------------------------------

struct BigAffine {
  big l[3][3], t[3];
};
BigAffine big_node(const Node& n) {
  const big x = n.rotation.x, y = n.rotation.y, z = n.rotation.z, w = n.rotation.w;
  const big k = big(2) / (x * x + y * y + z * z + w * w);
  const big R[3][3] = {{1 - k * (y * y + z * z), k * (x * y - w * z), k * (x * z + w * y)},
                       {k * (x * y + w * z), 1 - k * (x * x + z * z), k * (y * z - w * x)},
                       {k * (x * z - w * y), k * (y * z + w * x), 1 - k * (x * x + y * y)}};
  BigAffine a;
  const double s[3] = {n.scale.x, n.scale.y, n.scale.z};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a.l[r][c] = R[r][c] * s[c];
    a.t[r] = n.translation[r];
  }
  return a;
}
BigAffine big_world(const Scene& s, int node) {
  std::vector<int> chain;
  for (int n = node; n >= 0; n = s.nodes[size_t(n)].parent) chain.insert(chain.begin(), n);
  BigAffine w;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) w.l[r][c] = r == c ? 1 : 0;
  for (int n : chain) {
    const BigAffine m = big_node(s.nodes[size_t(n)]);
    BigAffine c;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) c.l[r][k] = w.l[r][0] * m.l[0][k] + w.l[r][1] * m.l[1][k] + w.l[r][2] * m.l[2][k];
      c.t[r] = w.l[r][0] * m.t[0] + w.l[r][1] * m.t[1] + w.l[r][2] * m.t[2] + w.t[r];
    }
    w = c;
  }
  return w;
}

// A random scene at magnitude `o`: a chain of `depth` rotated, translated
// (and scaled) nodes holding particles, and a camera under a chain of its
// own that starts with the same root, a few units from them.
Scene random_far_scene(std::mt19937_64& rng, double o, int depth) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_rotation = [&] {
    return glm::angleAxis(3.0 * u(rng), glm::normalize(vec3(u(rng), u(rng), u(rng)) + vec3(1e-3)));
  };
  Scene s;
  s.path = "<far>";
  auto add = [&](int parent, vec3 t, quat q, vec3 sc) {
    Node n;
    n.translation = t;
    n.rotation = q;
    n.scale = sc;
    n.parent = parent;
    s.nodes.push_back(n);
    const int id = int(s.nodes.size()) - 1;
    if (parent >= 0) s.nodes[size_t(parent)].children.push_back(id);
    else s.roots.push_back(id);
    return id;
  };
  int content = add(-1, o * vec3(u(rng), u(rng), u(rng)), random_rotation(), vec3(1.0));
  const int root = content;
  for (int i = 1; i < depth; ++i) content = add(content, o * vec3(u(rng), u(rng), u(rng)), random_rotation(), vec3(1.0));
  const int leaf = add(content, vec3(u(rng), u(rng), u(rng)), random_rotation(), vec3(1.25));
  // The camera: under the root, at the content leaf's world position plus a
  // few units, so that it sits next to the particles in any case.
  const BigAffine lw = big_world(s, leaf), rw = big_world(s, root);
  big rel[3], local[3];
  for (int r = 0; r < 3; ++r) rel[r] = lw.t[r] - rw.t[r];
  for (int r = 0; r < 3; ++r) local[r] = rw.l[0][r] * rel[0] + rw.l[1][r] * rel[1] + rw.l[2][r] * rel[2];  // R^T rel
  // A small turn: the particles stay in front of the eye.
  const quat turn = glm::angleAxis(0.3 * u(rng), glm::normalize(vec3(u(rng), u(rng), u(rng)) + vec3(1e-3)));
  const int cam = add(root, vec3(double(local[0]), double(local[1]), double(local[2]) + 6.0), turn, vec3(1.0));
  s.nodes[size_t(cam)].camera = 0;
  Camera c;
  c.name = "far";
  c.yfov = 0.6;
  c.aspect = 1.0;
  c.znear = 0.01;
  c.node = cam;
  s.cameras.push_back(c);
  ParticleSystem ps;
  ps.name = "p";
  ps.node = leaf;
  for (int i = 0; i < 16; ++i) {
    ps.positions.push_back(vec3(glm::vec3(vec3(u(rng), u(rng), u(rng)))));
    ps.radius.push_back(0.3);
    ps.density.push_back(1.0);
    ps.albedo.push_back(0.5);
  }
  s.particles.push_back(ps);
  return s;
}

// Worst |P - P_exact| / |P_exact| of every camera-space particle.
double worst_placement(const Scene& s, Placement placement) {
  const Pose pose = scene_pose(s, 0.0);
  const View view = make_view(s, 0, 0.0, 8, 8);
  // Every particle, none culled: a huge frustum.
  View all = view;
  all.tan_half_x = all.tan_half_y = 1e30;
  all.znear = -1e30;
  const std::vector<ViewParticle> got = view_particles(s, pose, all, nullptr, placement);
  const BigAffine pw = big_world(s, s.particles[0].node), cw = big_world(s, s.cameras[0].node);
  // The camera frame: Gram-Schmidt of the (rigid) camera's columns.
  big col[3][3];
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) col[c][r] = cw.l[r][c];
  auto dotb = [](const big* a, const big* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto norm = [&](big* a) {
    const big n = sqrt(dotb(a, a));
    for (int r = 0; r < 3; ++r) a[r] /= n;
  };
  norm(col[2]);
  {
    const big k = dotb(col[1], col[2]);
    for (int r = 0; r < 3; ++r) col[1][r] -= k * col[2][r];
    norm(col[1]);
    const big k0 = dotb(col[0], col[2]), k1 = dotb(col[0], col[1]);
    for (int r = 0; r < 3; ++r) col[0][r] -= k0 * col[2][r] + k1 * col[1][r];
    norm(col[0]);
  }
  EXPECT_EQ(got.size(), s.particles[0].positions.size());
  double worst = 0;
  for (const ViewParticle& vp : got) {
    const vec3& p = s.particles[0].positions[size_t(vp.index)];
    big world[3], d[3];
    for (int r = 0; r < 3; ++r) world[r] = pw.l[r][0] * p.x + pw.l[r][1] * p.y + pw.l[r][2] * p.z + pw.t[r];
    for (int r = 0; r < 3; ++r) d[r] = world[r] - cw.t[r];
    big want[3], err = 0;
    for (int c = 0; c < 3; ++c) want[c] = dotb(col[c], d);
    for (int c = 0; c < 3; ++c) err += (big(vp.p[c]) - want[c]) * (big(vp.p[c]) - want[c]);
    worst = std::max(worst, double(sqrt(err / dotb(want, want))));
  }
  return worst;
}

TEST(Placement, EyeRelativeIsExactToDoubleAtEveryMagnitude) {
  std::mt19937_64 rng(3);
  for (double o : {1.0, 1e5, 1e9, 1e12, 1e15}) {
    double worst = 0;
    for (int trial = 0; trial < 8; ++trial) worst = std::max(worst, worst_placement(random_far_scene(rng, o, 1 + trial % 4), Placement::eye_relative));
    // A few ulps of the distance from the eye, whatever the distance from the origin.
    EXPECT_LT(worst, 8 * 0x1p-53) << "at " << o;
  }
}

TEST(Placement, WorldThenCameraFailsFarOut) {  // the negative control: the same check catches the old composition
  std::mt19937_64 rng(3);
  double worst = 0;
  for (int trial = 0; trial < 8; ++trial) worst = std::max(worst, worst_placement(random_far_scene(rng, 1e12, 1 + trial % 4), Placement::world_then_camera));
  EXPECT_GT(worst, 1e-6);
}

// ---- mirrors and the far plane --------------------------------------------

// A scene with an off-centre particle and a quad, its camera under a node
// of scale `mirror_x` along x, and a far plane at `zfar` (0: none).
std::string mirror_scene(double mirror_x, double zfar) {
  scenes::Builder b(scenes::new_doc());
  scenes::Builder::Particles ps;
  ps.p = {vec3(0.6, 0.2, -4.0)};
  ps.r = {0.5};
  ps.tau = {2.0};
  ps.albedo = {0.5};
  const int pm = b.add_particles("p", "smoke", 0.0, ps);
  b.add_node({{"name", "p"}, {"mesh", pm}});
  const int mat = b.add_material("grey", vec3(0.5));
  const int quad = b.add_quad("wall", vec3(0.0, 0.0, -8.0), vec3(10, 0, 0), vec3(0, 10, 0), mat);
  b.add_node({{"name", "wall"}, {"mesh", quad}, {"rotation", {0.0, 0.2588190451, 0.0, 0.9659258263}}});
  b.add_camera("c", 0.8, 1.0, 0.1, zfar);
  const int cam = b.add_node({{"name", "cam"}, {"camera", 0}}, false);
  b.add_node({{"name", "rig"}, {"scale", {mirror_x, 1.0, 1.0}}, {"children", {cam}}});
  return b.finish();
}

ChannelImage render_text(const std::string& name, const std::string& text, int side = 24) {
  const Scene s = load_gltf(test::write_temp(name, text));
  ReferenceOptions ro;
  return render_reference(s, 0, 0.0, side, side, ro, nullptr);
}

TEST(Camera, AMirroringAncestorMirrorsTheImage) {
  const ChannelImage plain = render_text("mirror_plain.gltf", mirror_scene(1.0, 0.0));
  const ChannelImage mirrored = render_text("mirror_flip.gltf", mirror_scene(-1.0, 0.0));
  const int side = plain.width;
  double worst_mirror = 0, worst_same = 0;
  for (const char* ch : {"distance", "tau", "A"}) {
    const int c = plain.channel(ch);
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const double a = plain.at(x, y, c), m = mirrored.at(side - 1 - x, y, c), same = mirrored.at(x, y, c);
        worst_mirror = std::max(worst_mirror, std::abs(a - m) / std::max(1e-3, std::abs(a)));
        worst_same = std::max(worst_same, std::abs(a - same) / std::max(1e-3, std::abs(a)));
      }
  }
  EXPECT_LT(worst_mirror, 1e-5);  // the mirror image, to rounding of the mirrored rays
  EXPECT_GT(worst_same, 0.1);     // negative control: the scene is not symmetric, so it is not the same image
}

TEST(Camera, TheFarPlaneClipsSurfacesAndParticles) {
  const ChannelImage none = render_text("far_none.gltf", mirror_scene(1.0, 0.0));
  const ChannelImage cut = render_text("far_cut.gltf", mirror_scene(1.0, 4.0));  // the wall at depth ~8 beyond, the particle across 4
  const int d = none.channel("distance"), tau = none.channel("tau");
  size_t wall = 0, cut_particle = 0;
  for (int y = 0; y < none.height; ++y)
    for (int x = 0; x < none.width; ++x) {
      if (std::isfinite(none.at(x, y, d))) {
        ++wall;
        EXPECT_TRUE(std::isinf(cut.at(x, y, d))) << x << "," << y;  // beyond zfar: no surface
      }
      EXPECT_LE(cut.at(x, y, tau), none.at(x, y, tau));
      if (cut.at(x, y, tau) < 0.9f * none.at(x, y, tau)) ++cut_particle;
    }
  EXPECT_GT(wall, size_t(100));     // without zfar the wall shows: the check has something to clip
  EXPECT_GT(cut_particle, size_t(0));  // the particle behind depth 4 lost its far half
}

}  // namespace
}  // namespace sbv
