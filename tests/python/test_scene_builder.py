"""sbv.SceneBuilder: a scene from numpy arrays, written, validated and
checked against a brute-force optical depth computed here.

Usage: test_scene_builder.py SBV OUT_DIR [VALIDATOR_NODE_MODULES]
(PYTHONPATH holds the module). Each check is a function; a failure stops
the run with its message. The controls must fail: a brute force at another
time, a scene moved by a hair, a refused radius."""
import json, os, subprocess, sys

import numpy as np
import sbv

SBV, OUT = sys.argv[1], sys.argv[2]
VALIDATOR = sys.argv[3] if len(sys.argv) > 3 else ""
os.makedirs(OUT, exist_ok=True)
rng = np.random.default_rng(34)

# ---- the scene: random particles, a ground that cuts them, keyframes ------
N = 40
P0 = rng.uniform([-1.5, -0.4, -1.5], [1.5, 1.2, 1.5], (N, 3)).astype(np.float32)
P1 = (P0 + rng.uniform(-0.5, 0.5, (N, 3))).astype(np.float32)
P2 = (P1 + rng.uniform(-0.5, 0.5, (N, 3))).astype(np.float32)
R = rng.uniform(0.2, 0.6, N).astype(np.float32)
R2 = (R * 1.5).astype(np.float32)
TAU = rng.uniform(0.5, 3.0, N).astype(np.float32)
ALB = rng.uniform(0.0, 1.0, N).astype(np.float32)
COL = rng.uniform(0.0, 1.0, (N, 3)).astype(np.float32)
TIMES = [0.0, 1.0, 2.0]
F = 7  # fire particles, static, with a morph target weighted 0.25
FP = rng.uniform([-1, 0, -1], [1, 1, 1], (F, 3)).astype(np.float32)
FR = rng.uniform(0.3, 0.5, F).astype(np.float32)
FT = rng.uniform(1000, 1500, F).astype(np.float32)
FDT = np.full(F, -400, np.float32)
FDR = rng.uniform(-0.1, 0.1, F).astype(np.float32)
EYE, TARGET, YFOV, ZNEAR = (0.5, 1.5, 6.0), (0.0, 0.2, 0.0), 0.7, 0.1
GROUND = np.array([[-4, 0, -4], [4, 0, -4], [4, 0, 4], [-4, 0, 4]], np.float32)  # y = 0, cuts particles


def build(shift=0.0):
    b = sbv.SceneBuilder()
    b.add_particles("smoke", kind="smoke", g=0.2, positions=P0 + shift, radius=R, density=TAU, albedo=ALB, color=COL,
                    keyframes=[{"positions": P1 + shift}, {"positions": P2 + shift, "radius": R2}], times=TIMES)
    b.add_particles("fire", kind="fire", positions=FP, radius=FR, density=1.0, temperature=FT,
                    targets=[{"temperature": FDT, "radius": FDR}], weights=[0.25])
    b.add_mesh("ground", GROUND, indices=[[0, 2, 1], [0, 3, 2]], color=(0.5, 0.5, 0.45))
    b.add_camera("view", eye=EYE, target=TARGET, yfov=YFOV, aspect=1.0, znear=ZNEAR)
    b.add_light("sun", "directional", direction=(-0.3, -1, -0.4), intensity=2.0)
    return b


# Node is not built with the sanitizers: run it without the preloaded ASan.
NODE_ENV = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}


def check(ok, what):
    if not ok:
        print("FAIL", what)
        sys.exit(1)
    print("ok  ", what)


# ---- written as .gltf and .glb; the Khronos validator passes both ----------
gltf, glb = os.path.join(OUT, "built.gltf"), os.path.join(OUT, "built.glb")
build().write(gltf)
build().write(glb)
if VALIDATOR:
    v = subprocess.run(["node", os.path.join(os.path.dirname(__file__), "..", "gltf_validate.js"), VALIDATOR, gltf, glb],
                       capture_output=True, text=True, env=NODE_ENV)
    print(v.stdout.strip())
    check(v.returncode == 0, "the Khronos glTF-Validator reports no errors")
else:
    print("skip the Khronos glTF-Validator: no node_modules given")

# ---- a base scene with external files: one self-contained output ----------
duck = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenes", "duck-smoke", "duck-smoke.gltf")
orig = sbv.load(duck).info()
for ext in ("gltf", "glb"):
    out = os.path.join(OUT, "duck-plus." + ext)
    b = sbv.SceneBuilder(base=duck)
    b.add_particles("more", positions=P0 * 50, radius=20.0, density=0.02)
    b.write(out)
    got = sbv.load(out).info()
    check(got["triangles"] == orig["triangles"] and len(got["particle_systems"]) == len(orig["particle_systems"]) + 1 and
          got["particles"]["total"] == orig["particles"]["total"] + N and got["detail_textures"] == orig["detail_textures"],
          f"base scene kept, one system added ({ext})")
    check(len([f for f in os.listdir(OUT) if f.endswith((".bin", ".png"))]) == 0, f"the output needs no file beside it ({ext})")
if VALIDATOR:
    v = subprocess.run(["node", os.path.join(os.path.dirname(__file__), "..", "gltf_validate.js"), VALIDATOR,
                        os.path.join(OUT, "duck-plus.gltf"), os.path.join(OUT, "duck-plus.glb")], capture_output=True, text=True, env=NODE_ENV)
    print(v.stdout.strip())
    check(v.returncode == 0, "the Khronos glTF-Validator passes the scenes built on a base")

# A GLB base (the BIN chunk): the builder's own output, one more system.
b = sbv.SceneBuilder(base=glb)
b.add_particles("extra", kind="dust", positions=[[0, 3, 0]], radius=0.5, density=1.0)
b.write(os.path.join(OUT, "glb-plus.glb"))
plus = sbv.load(os.path.join(OUT, "glb-plus.glb"))
names = sorted(s_["name"] for s_ in plus.particle_systems)
check(names == ["extra", "fire", "smoke"] and np.array_equal(
    {s_["name"]: s_ for s_ in plus.particle_systems}["smoke"]["positions"], P0.astype(np.float64)), "a GLB base keeps its systems")

# ---- loads back identically, every attribute -------------------------------
for path in (gltf, glb):
    scene = sbv.load(path)
    systems = {s["name"]: s for s in scene.particle_systems}
    s, f = systems["smoke"], systems["fire"]
    check(s["kind"] == "smoke" and abs(s["g"] - 0.2) < 1e-12 and f["kind"] == "fire", f"{path}: kinds and g")
    check(np.array_equal(s["positions"], P0.astype(np.float64)), f"{path}: positions")
    check(np.array_equal(s["radius"], R) and np.array_equal(s["density"], TAU) and np.array_equal(s["albedo"], ALB),
          f"{path}: radius, density, albedo")
    check(len(s["targets"]) == 2, f"{path}: two keyframes are two morph targets")
    check(np.array_equal(s["targets"][0]["positions"], (P1 - P0).astype(np.float32)), f"{path}: keyframe 1 as a delta")
    check(np.array_equal(s["targets"][1]["radius"], (R2 - R).astype(np.float32)) and len(s["targets"][0]["radius"]) == 0,
          f"{path}: keyframe 2's radius, keyframe 1 leaves radius alone")
    check(np.array_equal(f["temperature"], FT) and np.array_equal(f["targets"][0]["temperature"], FDT) and
          np.array_equal(f["targets"][0]["radius"], FDR), f"{path}: fire temperature and its target")
    info = scene.info()
    cam = info["cameras"][0]
    check(cam["name"] == "view" and abs(np.radians(cam["yfov_deg"]) - YFOV) < 1e-12 and abs(cam["znear"] - ZNEAR) < 1e-12, f"{path}: camera")
    check(info["triangles"] == 2 and len(info["lights"]) == 1 and info["lights"][0]["type"] == "directional", f"{path}: mesh, light")
    check(len(info["animations"]) == 1 and abs(info["animations"][0]["duration"] - 2.0) < 1e-6, f"{path}: the keyframes' animation")
    check(not scene.warnings, f"{path}: no warnings")


# ---- the reference against a brute force computed here ---------------------
def look_at(eye, target, up=(0.0, 1.0, 0.0)):
    eye, target, up = map(np.asarray, (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    return np.stack([r, u, -f], axis=1)  # world_from_camera rotation, columns x, y, z


def brute_tau(t, W=48, H=48):
    """Optical depth per pixel under the default density model (article:
    tau (1 - d/r) along the chord), chords clipped by the near plane and
    the ground, particles interpolated linearly between keyframes."""
    k = min(int(t), 1)
    s = t - k
    keys = [(P0, R), (P1, R), (P2, R2)]
    P = (1 - s) * keys[k][0].astype(np.float64) + s * keys[k + 1][0].astype(np.float64)
    Rt = (1 - s) * keys[k][1].astype(np.float64) + s * keys[k + 1][1].astype(np.float64)
    centres = np.concatenate([P, FP.astype(np.float64)])
    radii = np.concatenate([Rt, np.maximum(FR.astype(np.float64) + 0.25 * FDR, 0.0)])
    taus = np.concatenate([TAU.astype(np.float64), np.ones(F)])
    M = look_at(EYE, TARGET)
    th = np.tan(YFOV / 2)
    j, i = np.mgrid[0:H, 0:W]
    x = (2 * (i + 0.5) / W - 1) * th * (W / H)
    y = (1 - 2 * (j + 0.5) / H) * th
    dc = np.stack([x, y, -np.ones_like(x)], -1)
    dc /= np.linalg.norm(dc, axis=-1, keepdims=True)
    d = dc @ M.T
    e = np.asarray(EYE)
    lo = ZNEAR / -dc[..., 2]  # the near plane, as a ray distance
    hit = -e[1] / d[..., 1]  # the ground y = 0 (within its 8 x 8 square)
    hp = e + hit[..., None] * d
    on = (d[..., 1] < 0) & (np.abs(hp[..., 0]) <= 4) & (np.abs(hp[..., 2]) <= 4)
    hi = np.where(on, hit, np.inf)
    tau = np.zeros((H, W))
    for c, r, k_ in zip(centres, radii, taus):
        if r <= 0:
            continue
        L = c - e
        tc = d @ L
        d2 = np.maximum(L @ L - tc * tc, 0.0)
        w2 = r * r - d2
        inside = w2 > 0
        w = np.sqrt(np.where(inside, w2, 0.0))
        a = np.maximum(tc - w, lo)
        b = np.minimum(tc + w, hi)
        seg = np.where(inside & (b > a), b - a, 0.0)
        tau += k_ * (1 - np.sqrt(d2) / r) * seg
    return tau


scene = sbv.load(gltf)
T = 1.5
ref = sbv.reference(scene, camera="view", time=T, size=(48, 48))
got = np.asarray(ref["tau"], dtype=np.float64)
want = brute_tau(T)
err = np.abs(got - want).max() / max(want.max(), 1e-30)
print(f"reference tau against the brute force at t = {T}: max relative error {err:.3g} (max tau {want.max():.3f})")
check(want.max() > 1.0 and err < 1e-5, "the reference's optical depth is the brute force's")
# Controls: the brute force at another time, and a scene moved by 1e-3.
other = np.abs(got - brute_tau(1.4)).max() / want.max()
check(other > 1e-3, f"control: the brute force at t = 1.4 differs ({other:.3g})")
moved = os.path.join(OUT, "moved.gltf")
build(shift=1e-3).write(moved)
mref = np.asarray(sbv.reference(sbv.load(moved), camera="view", time=T, size=(48, 48))["tau"], dtype=np.float64)
check(np.abs(mref - want).max() / want.max() > 1e-5, "control: a scene moved by 1e-3 is caught")

# ---- sbv validate runs on what the builder wrote ---------------------------
vout = os.path.join(OUT, "validate")
v = subprocess.run([SBV, "validate", gltf, "--camera", "view", "--size", "48x48", "--time", "1.5", "--metrics", "pixel",
                    "--methods", "spherical-exact,planar", "--out", vout], capture_output=True, text=True)
check(v.returncode == 0, "sbv validate runs on the built scene: " + v.stderr.strip()[-300:])
res = json.load(open(os.path.join(vout, "results.json")))
exact = res["results"]["spherical-exact"]["frames"][0]["pixel"]["alpha"]["max"]
planar = res["results"]["planar"]["frames"][0]["pixel"]["alpha"]["max"]
print(f"validate: alpha max error spherical-exact {exact:.3g}, planar {planar:.3g}")
# The ground cuts the particles: planar's seam shows, the exact interval's does not.
check(exact < 1e-4 and planar > 0.1, "validate measures the built scene: spherical-exact exact, planar's clipping seam")

# ---- bad input is refused, naming the system and the attribute -------------
def refused(fn, text):
    try:
        fn()
    except sbv.Error as e:
        return text in str(e), str(e)
    return False, "not refused"

for what, fn, text in [
    ("a negative radius", lambda: sbv.SceneBuilder().add_particles("p", positions=P0, radius=-R, density=TAU), "particles p: radius: particle 0"),
    ("a radius list of the wrong length", lambda: sbv.SceneBuilder().add_particles("p", positions=P0, radius=R[:3], density=TAU), "particles p: radius"),
    ("fire without temperature", lambda: sbv.SceneBuilder().add_particles("f", kind="fire", positions=P0, radius=R, density=TAU), "temperature"),
    ("an unknown kind", lambda: sbv.SceneBuilder().add_particles("k", kind="steam", positions=P0, radius=R, density=TAU), "kind"),
    ("keyframes without times", lambda: sbv.SceneBuilder().add_particles("p", positions=P0, radius=R, density=TAU, keyframes=[{"positions": P1}]), "times"),
    ("a mesh index past its vertices", lambda: sbv.SceneBuilder().add_mesh("m", GROUND, indices=[[0, 1, 9]]), "mesh m: indices"),
]:
    ok, msg = refused(fn, text)
    check(ok, f"refused: {what} ({msg})")
# Control: a valid radius is not refused by the same call.
ok, msg = refused(lambda: sbv.SceneBuilder().add_particles("p", positions=P0, radius=R, density=TAU), "radius")
check(not ok, "control: a valid system is accepted")
print("all scene-builder checks passed")
