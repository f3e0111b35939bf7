// The certified reference (docs/design.md, "Error bounds"): double-double arithmetic and
// eye-relative placement against Boost.Multiprecision at 50 digits, at
// every magnitude glTF can hold, each with a negative control that must
// fail; mirrored cameras; the far plane.
#include "gltf_builder.h"
#include <sbv/math/dd.h>
#include <sbv/app/gates.h>
#include <sbv/app/validation.h>
#include <sbv/scene/animation.h>
#include <sbv/scene/camera.h>
#include <sbv/scene/gltf_load.h>
#include "test_util.h"
#include <sbv/shade/volume.h>
#include <sbv/trace/reference.h>

#include <boost/math/constants/constants.hpp>
#include <boost/multiprecision/cpp_bin_float.hpp>
#include <gtest/gtest.h>

#include <array>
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

// The camera of `s` in 50 digits: its frame (Gram-Schmidt of its world
// columns, as glTF cameras are rigid) and eye, and pixel rays.
struct BigView {
  big col[3][3], eye[3], tan_half;
  int w, h;
  BigView(const Scene& s, int width, int height) : w(width), h(height) {
    const BigAffine cw = big_world(s, s.cameras[0].node);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) col[c][r] = cw.l[r][c];
    for (int r = 0; r < 3; ++r) eye[r] = cw.t[r];
    norm(col[2]);
    big k = dot3(col[1], col[2]);
    for (int r = 0; r < 3; ++r) col[1][r] -= k * col[2][r];
    norm(col[1]);
    const big k0 = dot3(col[0], col[2]), k1 = dot3(col[0], col[1]);
    for (int r = 0; r < 3; ++r) col[0][r] -= k0 * col[2][r] + k1 * col[1][r];
    norm(col[0]);
    tan_half = tan(big(s.cameras[0].yfov) / 2);
  }
  static big dot3(const big* a, const big* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  static void norm(big* a) {
    const big n = sqrt(dot3(a, a));
    for (int r = 0; r < 3; ++r) a[r] /= n;
  }
  // A world point (node world transform `m`, object point p) in camera space.
  void to_camera(const BigAffine& m, const vec3& p, big* out) const {
    big d[3];
    for (int r = 0; r < 3; ++r) d[r] = m.l[r][0] * p.x + m.l[r][1] * p.y + m.l[r][2] * p.z + m.t[r] - eye[r];
    for (int c = 0; c < 3; ++c) out[c] = dot3(col[c], d);
  }
  void ray(int x, int y, big* v) const {
    v[0] = (2 * (big(x) + big(0.5)) / w - 1) * tan_half * big(w) / big(h);
    v[1] = (1 - 2 * (big(y) + big(0.5)) / h) * tan_half;
    v[2] = -1;
    norm(v);
  }
};

// Worst |P - P_exact| / |P_exact| of every camera-space particle.
double worst_placement(const Scene& s, Placement placement) {
  const Pose pose = scene_pose(s, 0.0);
  const View view = make_view(s, 0, 0.0, 8, 8);
  // Every particle, none culled: a huge frustum.
  View all = view;
  all.tan_half_x = all.tan_half_y = 1e30;
  all.znear = -1e30;
  const std::vector<ViewParticle> got = view_particles(s, pose, all, nullptr, placement);
  const BigAffine pw = big_world(s, s.particles[0].node);
  const BigView bv(s, view.width, view.height);
  EXPECT_EQ(got.size(), s.particles[0].positions.size());
  double worst = 0;
  for (const ViewParticle& vp : got) {
    big want[3], err = 0;
    bv.to_camera(pw, s.particles[0].positions[size_t(vp.index)], want);
    for (int c = 0; c < 3; ++c) err += (big(vp.p[c]) - want[c]) * (big(vp.p[c]) - want[c]);
    worst = std::max(worst, double(sqrt(err / BigView::dot3(want, want))));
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

// ---- certified bounds ------------------------------------------------------

// random_far_scene with a triangle behind the particles (a wall 20 across,
// 2 beyond the content leaf's origin, facing the camera's side).
Scene far_scene_with_wall(std::mt19937_64& rng, double o, int depth) {
  Scene s = random_far_scene(rng, o, depth);
  Mesh m;
  m.name = "wall";
  m.positions = {vec3f(-20, -20, -2.5f), vec3f(20, -20, -2.5f), vec3f(0, 25, -2.5f)};
  m.indices = {0, 1, 2};
  s.meshes.push_back(m);
  // Under the camera's parent chain so that it sits behind the particles as
  // the camera sees them: the camera's parent is the root.
  Node wall;
  wall.name = "wall";
  wall.parent = s.nodes[size_t(s.cameras[0].node)].parent;
  wall.translation = s.nodes[size_t(s.cameras[0].node)].translation - vec3(0.0, 0.0, 6.0);
  s.nodes.push_back(wall);
  const int id = int(s.nodes.size()) - 1;
  s.nodes[size_t(wall.parent)].children.push_back(id);
  s.instances.push_back({0, id});
  return s;
}

struct BoundCheck {
  size_t pixels = 0, hits = 0, surface = 0, violations = 0;
  double worst_ratio = 0;        // |error| / (bound + float rounding), worst
  std::vector<double> rel_bound; // tau.bound / tau on hit pixels
};

// Every pixel's tau, A and distance against 50 digits: the error of each
// float channel must stay within its bound channel plus the float's own
// rounding (2^-24 relative).
BoundCheck check_bounds(const Scene& s, Fault fault) {
  const int side = 16;
  ReferenceOptions ro;
  ro.density = density_model("constant");
  ro.blend = false;
  ro.fault = fault;
  const ChannelImage img = render_reference(s, 0, 0.0, side, side, ro, nullptr);
  const BigView bv(s, side, side);
  const ParticleSystem& ps = s.particles[0];
  const BigAffine pw = big_world(s, ps.node);
  const big det = pw.l[0][0] * (pw.l[1][1] * pw.l[2][2] - pw.l[1][2] * pw.l[2][1]) -
                  pw.l[0][1] * (pw.l[1][0] * pw.l[2][2] - pw.l[1][2] * pw.l[2][0]) +
                  pw.l[0][2] * (pw.l[1][0] * pw.l[2][1] - pw.l[1][1] * pw.l[2][0]);
  const big rs = cbrt(abs(det));
  std::vector<std::array<big, 3>> P(ps.positions.size());
  for (size_t i = 0; i < P.size(); ++i) bv.to_camera(pw, ps.positions[i], P[i].data());
  std::array<big, 3> T[3];
  const BigAffine ww = big_world(s, s.instances[0].node);
  for (int k = 0; k < 3; ++k) bv.to_camera(ww, vec3(s.meshes[0].positions[size_t(k)]), T[k].data());
  const big znear = s.cameras[0].znear;
  BoundCheck out;
  auto score = [&](double got, const big& want, double bound) {
    const big slack = big(bound) + abs(big(got)) * big(0x1p-24) + big(1e-300);
    const double ratio = double(abs(big(got) - want) / slack);
    out.worst_ratio = std::max(out.worst_ratio, ratio);
    if (ratio > 1) ++out.violations;
  };
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      big v[3];
      bv.ray(x, y, v);
      const big tnear = znear / -v[2];
      // The wall (Moller-Trumbore in 50 digits).
      big e1[3], e2[3], pv[3], sv[3], qv[3];
      for (int r = 0; r < 3; ++r) {
        e1[r] = T[1][size_t(r)] - T[0][size_t(r)];
        e2[r] = T[2][size_t(r)] - T[0][size_t(r)];
        sv[r] = -T[0][size_t(r)];
      }
      auto cross = [](const big* a, const big* b, big* c) {
        c[0] = a[1] * b[2] - a[2] * b[1];
        c[1] = a[2] * b[0] - a[0] * b[2];
        c[2] = a[0] * b[1] - a[1] * b[0];
      };
      cross(v, e2, pv);
      cross(sv, e1, qv);
      const big dt = BigView::dot3(e1, pv);
      const big b1 = BigView::dot3(sv, pv) / dt, b2 = BigView::dot3(v, qv) / dt, tw = BigView::dot3(e2, qv) / dt;
      const bool wall = b1 >= 0 && b2 >= 0 && b1 + b2 <= 1 && tw > tnear;
      const big tend = wall ? tw : big(1e300);
      big tau = 0;
      for (size_t i = 0; i < P.size(); ++i) {
        const big tc = BigView::dot3(P[i].data(), v);
        big d2 = 0;
        for (int r = 0; r < 3; ++r) d2 += (P[i][size_t(r)] - tc * v[r]) * (P[i][size_t(r)] - tc * v[r]);
        const big rr = big(ps.radius[i]) * rs;
        if (d2 >= rr * rr) continue;
        const big w = sqrt(rr * rr - d2);
        const big a = std::max(tc - w, tnear), b = std::min(tc + w, tend);
        if (b > a) tau += big(ps.density[i]) / rs * (b - a);
      }
      ++out.pixels;
      const double got_tau = img.at(x, y, img.channel("tau")), got_a = img.at(x, y, img.channel("A"));
      score(got_tau, tau, img.at(x, y, img.channel("tau.bound")));
      score(got_a, -boost::multiprecision::expm1(-tau), img.at(x, y, img.channel("A.bound")));
      const double got_d = img.at(x, y, img.channel("distance")), bound_d = img.at(x, y, img.channel("distance.bound"));
      if (wall) {
        ++out.surface;
        if (std::isfinite(got_d)) score(got_d, tw, bound_d);
        else if (std::isfinite(bound_d)) score(1.0, big(0), 0.0);  // a miss that the bound does not allow
      } else if (std::isfinite(got_d) && std::isfinite(bound_d)) {
        score(1.0, big(0), 0.0);  // a hit where there is none, with a finite bound
      }
      if (tau > 0) {
        ++out.hits;
        out.rel_bound.push_back(double(big(img.at(x, y, img.channel("tau.bound"))) / tau));
      }
    }
  return out;
}

TEST(Bounds, HoldAgainst50DigitsAtEveryMagnitude) {
  std::mt19937_64 rng(17);
  for (double o : {1.0, 1e5, 1e9, 1e12, 1e15}) {
    BoundCheck all;
    for (int trial = 0; trial < 3; ++trial) {
      const BoundCheck c = check_bounds(far_scene_with_wall(rng, o, 1 + trial), Fault::none);
      all.pixels += c.pixels;
      all.hits += c.hits;
      all.surface += c.surface;
      all.violations += c.violations;
      all.worst_ratio = std::max(all.worst_ratio, c.worst_ratio);
      all.rel_bound.insert(all.rel_bound.end(), c.rel_bound.begin(), c.rel_bound.end());
    }
    EXPECT_EQ(all.violations, 0u) << "at " << o << ": worst error / bound " << all.worst_ratio;
    ASSERT_GT(all.hits, 50u) << "at " << o;
    ASSERT_GT(all.surface, 50u) << "at " << o;
    // Not vacuous: the median bound is a few hundred ulps of tau at most.
    std::nth_element(all.rel_bound.begin(), all.rel_bound.begin() + all.rel_bound.size() / 2, all.rel_bound.end());
    EXPECT_LT(all.rel_bound[all.rel_bound.size() / 2], 1e-12) << "at " << o;
    std::printf("bounds at %g: %zu pixels, worst error / bound %.3g, median tau.bound / tau %.3g\n", o, all.pixels, all.worst_ratio,
                all.rel_bound[all.rel_bound.size() / 2]);
  }
}

TEST(Bounds, AFaultyPlacementBreaksThem) {  // the negative control: the check sees a reference outside its bounds
  std::mt19937_64 rng(17);
  size_t violations = 0;
  for (int trial = 0; trial < 3; ++trial) violations += check_bounds(far_scene_with_wall(rng, 1e12, 1 + trial), Fault::world_then_camera).violations;
  EXPECT_GT(violations, 0u);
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

// ---- radiance where density is linear and sources differ ------------------

namespace {
big big_G(const big& s, const big& d) { return (s * sqrt(s * s + d * d) + (d > 0 ? d * d * asinh(s / d) : big(0))) / 2; }
// Linear model, 50 digits: depth over [a, b] of a chord (tc, d), and extinction at t.
big big_depth(const RaySegment& g, const big& a, const big& b) {
  const big lo = std::max(a, big(g.a)), hi = std::min(b, big(g.b));
  if (!(hi > lo)) return 0;
  const big d = g.chord.d, s1 = lo - g.chord.tc, s2 = hi - g.chord.tc;
  return big(g.tau) * ((s2 - s1) - (big_G(s2, d) - big_G(s1, d)) / big(g.r));
}
big big_sigma(const RaySegment& g, const big& t) {
  if (t < big(g.a) || t > big(g.b)) return 0;
  const big s = t - g.chord.tc, h = sqrt(s * s + big(g.chord.d) * big(g.chord.d));
  return big(g.tau) * std::max(big(0), 1 - h / big(g.r));
}
// The red radiance of the segments, 50 digits: composite 12-point
// Gauss-Legendre between every breakpoint (segment ends and closest
// points), far past the double answer's digits.
big big_radiance(const std::vector<RaySegment>& segs) {
  std::vector<big> cuts;
  for (const RaySegment& g : segs) {
    cuts.push_back(g.a);
    cuts.push_back(g.b);
    if (g.chord.tc > g.a && g.chord.tc < g.b) cuts.push_back(g.chord.tc);
  }
  std::sort(cuts.begin(), cuts.end());
  // Gauss-Legendre nodes on [-1, 1] by Newton on P_12 in 50 digits.
  const int n = 12;
  std::vector<big> x(n), w(n);
  const big pi = boost::math::constants::pi<big>();
  for (int i = 0; i < n; ++i) {
    big z = cos(pi * (i + big(0.75)) / (n + big(0.5))), dp = 0;
    for (int it = 0; it < 100; ++it) {
      big p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const big p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const big dz = p1 / dp;
      z -= dz;
      if (abs(dz) < big("1e-45")) break;
    }
    x[size_t(i)] = z;
    w[size_t(i)] = 2 / ((1 - z * z) * dp * dp);
  }
  // Panels graded geometrically towards both ends of every piece (halving
  // 40 times), so that the near-kink of sqrt(s^2 + d^2) at a closest point
  // with d ~ 1e-6 r is resolved.
  big L = 0;
  for (size_t c = 0; c + 1 < cuts.size(); ++c) {
    const big lo0 = cuts[c], hi0 = cuts[c + 1];
    if (!(hi0 > lo0)) continue;
    std::vector<big> edges = {lo0, hi0, (lo0 + hi0) / 2};
    big f = (hi0 - lo0) / 2;
    for (int k = 0; k < 40; ++k) {
      f /= 2;
      edges.push_back(lo0 + f);
      edges.push_back(hi0 - f);
    }
    std::sort(edges.begin(), edges.end());
    for (size_t p = 0; p + 1 < edges.size(); ++p) {
      const big lo = edges[p], hi = edges[p + 1];
      const big m = (lo + hi) / 2, h = (hi - lo) / 2;
      for (int i = 0; i < n; ++i) {
        const big t = m + h * x[size_t(i)];
        big depth = 0, emit = 0;
        for (const RaySegment& g : segs) {
          depth += big_depth(g, big(cuts.front()), t);
          emit += big_sigma(g, t) * big(g.source.x);
        }
        L += h * w[size_t(i)] * exp(-depth) * emit;
      }
    }
  }
  return L;
}

// Two or three overlapping particles on one ray, linear density, different
// red sources, chords from near-axis (d ~ 1e-6 r) to near-tangent.
std::vector<RaySegment> random_overlap(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<RaySegment> segs;
  const int n = 2 + int(rng() % 2);
  for (int i = 0; i < n; ++i) {
    RaySegment g;
    g.r = 0.5 + u(rng);
    const double tc = 5.0 + 0.8 * u(rng);
    const double d = g.r * (u(rng) < 0.3 ? 1e-6 * u(rng) : 0.95 * u(rng));
    g.chord = SphereChord{tc, d, std::sqrt((g.r - d) * (g.r + d)), true};
    g.a = tc - g.chord.w;
    g.b = tc + g.chord.w;
    g.tau = 0.2 + 3.0 * u(rng);
    g.source = vec3(0.1 + u(rng), 0.5, 0.5);
    g.depth = optical_depth(density_model("linear"), g.tau, g.r, g.chord, g.a, g.b);
    g.id = i;
    segs.push_back(g);
  }
  return segs;
}
}  // namespace

TEST(Radiance, LinearDensityWithDifferentSourcesIsExactTo1e12) {
  std::mt19937_64 rng(5);
  IntegrateScratch scratch;
  double worst = 0, worst_gauss8 = 0, worst_tau = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const std::vector<RaySegment> segs = random_overlap(rng);
    const big want = big_radiance(segs);
    const RayIntegral got = integrate_exact(segs, density_model("linear"), &scratch);
    big tau_want = 0;
    for (const RaySegment& g : segs) tau_want += big_depth(g, big(g.a), big(g.b));
    worst_tau = std::max(worst_tau, rel_err(big(got.tau), tau_want));
    worst = std::max(worst, rel_err(big(got.radiance.x), want));
    worst_gauss8 = std::max(
        worst_gauss8, rel_err(big(integrate_exact(segs, density_model("linear"), &scratch, SourceQuadrature::gauss8).radiance.x), want));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(worst_tau, 1e-14);    // the summed depth of the pieces, closed form or quadrature
  EXPECT_GT(worst_gauss8, 1e-9);  // negative control: the fixed rule the reference used before
  std::printf("radiance: adaptive %.3g, gauss8 %.3g; tau %.3g (worst relative, 12 rays)\n", worst, worst_gauss8, worst_tau);
}

}  // namespace
}  // namespace sbv

namespace sbv {
namespace {

// A gate on the reference's bounds: held, failed when set below them (the
// negative control), and refused on a method or a metric it does not fit.
TEST(Bounds, AGateCanRequireThem) {
  nlohmann::json results = {{"results", nlohmann::json::object()}, {"metrics", nlohmann::json::array()}, {"times", {0.0}}};
  results["reference"]["seconds"] = 1.0;
  results["reference"]["frames"] = nlohmann::json::array();
  results["reference"]["bounds"]["tau"] = {{"max", 3e-11}, {"unbounded_pixels", 0}};
  auto gates = [&](const std::string& entry) {
    const std::string path = test::write_temp("bound_gate.json", "{\"thresholds\": [" + entry + "]}");
    return summarize(evaluate_gates(results, load_thresholds(path, validate_gate_catalog())));
  };
  EXPECT_EQ(gates(R"({"metric": "bounds.tau.max", "method": "reference", "bound": 1e-9, "reason": "r"})").failed, 0);
  EXPECT_EQ(gates(R"({"metric": "bounds.tau.max", "method": "reference", "bound": 1e-12, "reason": "r"})").failed, 1);
  EXPECT_THROW(gates(R"({"metric": "bounds.tau.max", "method": "planar", "bound": 1, "reason": "r"})"), Error);
  EXPECT_THROW(gates(R"({"metric": "pixel.alpha.rmse", "method": "reference", "bound": 1, "reason": "r"})"), Error);
}

}  // namespace
}  // namespace sbv
